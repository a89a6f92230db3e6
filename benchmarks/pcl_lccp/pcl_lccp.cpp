// PCL's LCCP segmentation of one cloud, for benchmarks/segmentation.py.
//
// Reads a PCD (x y z, optionally rgb/rgba), runs pcl::SupervoxelClustering and
// pcl::LCCPSegmentation the way PCL's example_lccp_segmentation does, and writes one label per
// input point, one per line, in input order: the LCCP segment, or -1 for a point no supervoxel
// reached (non-finite points included). On stdout it prints `key value` lines: the time of the
// segmentation alone (reading and writing excluded) and the number of supervoxels and segments.
//
// Usage: pcl_lccp IN.pcd OUT.txt [--voxel M] [--seed M] [--color W] [--spatial W] [--normal W]
//        [--concavity DEG] [--smoothness T] [--no-smoothness] [--sanity] [--k K] [--min-size N]

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <set>
#include <string>

#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>
#include <pcl/segmentation/lccp_segmentation.h>
#include <pcl/segmentation/supervoxel_clustering.h>

using PointT = pcl::PointXYZRGBA;

namespace {

int usage(const char* program) {
  std::fprintf(stderr,
               "usage: %s IN.pcd OUT.txt [--voxel M] [--seed M] [--color W] [--spatial W] [--normal W]\n"
               "       [--concavity DEG] [--smoothness T] [--no-smoothness] [--sanity] [--k K] [--min-size N]\n",
               program);
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) return usage(argv[0]);
  const std::string in_path = argv[1], out_path = argv[2];
  // PCL's example defaults (examples/segmentation/example_lccp_segmentation.cpp).
  float voxel = 0.0075f, seed = 0.03f, color = 0.0f, spatial = 1.0f, normal = 4.0f;
  float concavity = 10.0f, smoothness = 0.1f;
  bool use_smoothness = true, sanity = false;
  unsigned int k_factor = 0, min_size = 0;
  for (int i = 3; i < argc; ++i) {
    const std::string flag = argv[i];
    const bool has_value = i + 1 < argc;
    if (flag == "--sanity") sanity = true;
    else if (flag == "--no-smoothness") use_smoothness = false;
    else if (!has_value) return usage(argv[0]);
    else if (flag == "--voxel") voxel = std::strtof(argv[++i], nullptr);
    else if (flag == "--seed") seed = std::strtof(argv[++i], nullptr);
    else if (flag == "--color") color = std::strtof(argv[++i], nullptr);
    else if (flag == "--spatial") spatial = std::strtof(argv[++i], nullptr);
    else if (flag == "--normal") normal = std::strtof(argv[++i], nullptr);
    else if (flag == "--concavity") concavity = std::strtof(argv[++i], nullptr);
    else if (flag == "--smoothness") smoothness = std::strtof(argv[++i], nullptr);
    else if (flag == "--k") k_factor = static_cast<unsigned int>(std::strtoul(argv[++i], nullptr, 10));
    else if (flag == "--min-size") min_size = static_cast<unsigned int>(std::strtoul(argv[++i], nullptr, 10));
    else return usage(argv[0]);
  }

  pcl::PointCloud<PointT>::Ptr cloud(new pcl::PointCloud<PointT>);
  if (pcl::io::loadPCDFile<PointT>(in_path, *cloud) < 0 || cloud->empty()) {
    std::fprintf(stderr, "error: cannot read a point cloud from %s\n", in_path.c_str());
    return 3;
  }

  const auto start = std::chrono::steady_clock::now();
  pcl::SupervoxelClustering<PointT> super(voxel, seed);
  // No depth-dependent voxel grid: both implementations voxelise in metres.
  super.setUseSingleCameraTransform(false);
  super.setInputCloud(cloud);
  super.setColorImportance(color);
  super.setSpatialImportance(spatial);
  super.setNormalImportance(normal);
  std::map<std::uint32_t, pcl::Supervoxel<PointT>::Ptr> clusters;
  super.extract(clusters);
  std::multimap<std::uint32_t, std::uint32_t> adjacency;
  super.getSupervoxelAdjacency(adjacency);
  const auto supervoxels_done = std::chrono::steady_clock::now();

  pcl::LCCPSegmentation<PointT> lccp;
  lccp.setConcavityToleranceThreshold(concavity);
  lccp.setSanityCheck(sanity);
  lccp.setSmoothnessCheck(use_smoothness, voxel, seed, smoothness);
  lccp.setKFactor(k_factor);
  lccp.setInputSupervoxels(clusters, adjacency);
  lccp.setMinSegmentSize(min_size);
  lccp.segment();
  pcl::PointCloud<pcl::PointXYZL>::Ptr labeled = super.getLabeledCloud();
  lccp.relabelCloud(*labeled);
  const auto done = std::chrono::steady_clock::now();

  std::ofstream out(out_path);
  std::set<std::uint32_t> segments;
  for (const auto& point : labeled->points) {
    // getLabeledCloud gives label 0 to points without a supervoxel; LCCP numbers segments from 1.
    if (point.label == 0) {
      out << "-1\n";
    } else {
      out << point.label << "\n";
      segments.insert(point.label);
    }
  }
  if (!out) {
    std::fprintf(stderr, "error: cannot write %s\n", out_path.c_str());
    return 4;
  }
  const auto seconds = [](auto a, auto b) { return std::chrono::duration<double>(b - a).count(); };
  std::printf("points %zu\n", cloud->size());
  std::printf("supervoxels %zu\n", clusters.size());
  std::printf("segments %zu\n", segments.size());
  std::printf("supervoxel_s %.6f\n", seconds(start, supervoxels_done));
  std::printf("lccp_s %.6f\n", seconds(supervoxels_done, done));
  std::printf("total_s %.6f\n", seconds(start, done));
  return 0;
}
