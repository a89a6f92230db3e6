# PCL's SupervoxelClustering + LCCPSegmentation as a command-line baseline for benchmarks/segmentation.py,
# which runs `make -C benchmarks/pcl_lccp BUILD=<repo>/build/pcl_lccp`.
# Needs PCL's headers and pkg-config files: apt-get install libpcl-dev g++ pkg-config
#
# pkg-config rather than CMake: Debian's PCLConfig.cmake loads VTK's, whose MPI target does not
# resolve without MPI's development files, though this program links neither VTK nor MPI.

BUILD ?= ../../build/pcl_lccp
CXX ?= g++
CXXFLAGS ?= -O2 -DNDEBUG
PCL_PACKAGES := pcl_segmentation pcl_io

$(BUILD)/pcl_lccp: pcl_lccp.cpp Makefile
	@mkdir -p $(BUILD)
	$(CXX) $(CXXFLAGS) -std=c++17 -o $@ $< $$(pkg-config --cflags --libs $(PCL_PACKAGES))

.PHONY: clean
clean:
	rm -f $(BUILD)/pcl_lccp
