"""The scene report (wba_rules.report, wba report): images, the interactive page, its surfaces, from a KB."""

from __future__ import annotations

import dataclasses
import io
import re
import warnings

import numpy as np
import pytest
from PIL import Image

from tests.conftest import REPO
from wba_rules import ExtractionParams, extract_primitives
from wba_rules.cli.main import main
from wba_rules.errors import OutputError, ParameterError, WbaWarning
from wba_rules.input import cloud_from_array, load_cloud, world_frame
from wba_rules.kb import KnowledgeBase
from wba_rules.perception.primitive import Primitive
from wba_rules.perception.records import PrimitivesDocument
from wba_rules.perception.synthetic import make_scene
from wba_rules.report import REPORT_FILES, affordance_tags, cloud_in_world, primitive_mesh, report_from_kb, write_report
from wba_rules.report.html import scene_figure
from wba_rules.report.scene import prepare_scene
from wba_rules.rules import derive, derive_into, load_ruleset
from wba_rules.validation import Observation, observe
from wba_rules.validation.ledger import belief_rows

ARMAR = REPO / "rulesets" / "armar3.yaml"
_IDS_IN_TABLE = re.compile(r'<tr id="primitive-([^"]+)">')


@pytest.fixture(scope="module")
def synthetic(tmp_path_factory):
    """make_scene's room corner saved as a file, its extraction (world frame), and armar3's hypotheses."""
    folder = tmp_path_factory.mktemp("scene")
    scene = make_scene(0, noise_m=0.002, spacing_m=0.012)
    np.save(folder / "scene.npy", scene.points)
    cloud = load_cloud(folder / "scene.npy", sensor=scene.sensor)
    extraction = extract_primitives(cloud, ExtractionParams(curved_fit="orthogonal"),
                                    frame=world_frame(cloud, up=[0, 0, 1]), rng=0)
    document = PrimitivesDocument.from_extraction(extraction)
    kinds = {p.type for p in extraction.primitives}
    assert kinds == {"plane", "cylinder", "sphere"}, kinds  # the scene shows every type
    return {"folder": folder, "scene": scene, "extraction": extraction, "document": document,
            "cloud": cloud_in_world(extraction.cloud, extraction.frame.world_from_input),
            "derivation": derive(load_ruleset(ARMAR), document)}


@pytest.fixture(scope="module")
def report(synthetic, tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    grasp = synthetic["extraction"].primitives[-1]
    files = write_report(out, cloud=synthetic["cloud"], primitives=synthetic["extraction"].primitives,
                         hypotheses=synthetic["derivation"], labels=synthetic["scene"].labels,
                         grasp_points=[(grasp.id, grasp.centroid, (0.0, 0.0, -1.0))], title="room corner")
    return out, files


def _colours(data: bytes) -> int:
    image = Image.open(io.BytesIO(data))
    assert image.format == "PNG"
    return len(image.convert("RGB").getcolors(maxcolors=1 << 24))


def test_every_file_is_written_and_each_image_is_a_png_of_many_colours(report):
    out, files = report
    assert files == [out / name for name in REPORT_FILES]
    for path in files[:-1]:
        Image.open(path).verify()  # a complete PNG, checksums and all
        assert _colours(path.read_bytes()) > 50, path.name
    images = {p.name: p.read_bytes() for p in files[:-1]}
    assert len(set(images.values())) == len(images)  # four different pictures
    assert sorted(p.name for p in out.iterdir()) == sorted(REPORT_FILES)  # no temporary file left


def test_the_page_is_self_contained_and_names_every_primitive_and_its_affordances(report, synthetic):
    out, _ = report
    page = (out / "scene.html").read_text(encoding="utf-8")
    assert "<script src=" not in page and 'src="http' not in page  # plotly.js inline: no network
    assert "Plotly.newPlot" in page or "Plotly.react" in page
    ids = [p.id for p in synthetic["extraction"].primitives]
    assert _IDS_IN_TABLE.findall(page) == ids
    rows = {m.group(1): m.group(2) for m in re.finditer(r'<tr id="primitive-([^"]+)">(.*?)</tr>', page)}
    for record in synthetic["derivation"].records():
        assert f"{record['affordance']}: confidence {record['confidence']:.2f}" in rows[record["primitive_id"]]
    assert "room corner" in page


@pytest.mark.parametrize("kind", ["plane", "cylinder", "sphere"])
def test_each_surface_of_the_page_lies_where_its_primitive_is(synthetic, kind):
    cloud, primitives = synthetic["cloud"], synthetic["extraction"].primitives
    figure = scene_figure(prepare_scene(cloud, primitives))
    meshes = {trace["meta"]: trace for trace in figure["data"] if trace["type"] == "mesh3d"}
    assert list(meshes) == [p.id for p in primitives]
    for p in (p for p in primitives if p.type == kind):
        trace = meshes[p.id]
        vertices = np.column_stack([trace["x"], trace["y"], trace["z"]])
        triangles = np.column_stack([trace["i"], trace["j"], trace["k"]])
        assert triangles.min() == 0 and triangles.max() == len(vertices) - 1
        if kind == "sphere":
            assert np.allclose(np.linalg.norm(vertices - p.center, axis=1), p.radius, atol=1e-9)
        elif kind == "cylinder":
            along = (vertices - p.point) @ np.asarray(p.axis)
            across = np.linalg.norm(vertices - p.point - np.outer(along, p.axis), axis=1)
            assert np.allclose(across, p.radius, atol=1e-9)
            assert np.allclose(np.abs(along), p.length / 2, atol=1e-9)  # its two ends
        else:
            assert np.allclose(vertices @ np.asarray(p.normal) + p.offset, 0.0, atol=1e-9)
            # the outline is the hull of the inliers projected onto the plane: each corner is one of them
            inliers = cloud.points[np.searchsorted(cloud.source_indices, p.inlier_indices)]
            off_plane = np.abs(inliers @ np.asarray(p.normal) + p.offset).max()
            nearest = np.linalg.norm(vertices[1:, None] - inliers[None], axis=2).min(axis=1)
            assert (nearest <= off_plane + 1e-9).all()
            assert np.allclose(vertices[0], vertices[1:].mean(axis=0))  # the fan's centre


def _primitive(kind: str, **model) -> Primitive:
    return Primitive(id="X", type=kind, area=1.0, centroid=(0.0, 0.0, 0.0), extent=(0.4, 0.2, 0.0),
                     extent_axes=((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)), inlier_count=0,
                     inlier_indices=np.zeros(0, dtype=np.int64), rms=0.0, coverage=1.0, segment=0, **model)


def test_the_surfaces_of_primitives_without_inliers():
    axis = np.array([1.0, 2.0, 2.0]) / 3
    cylinder = _primitive("cylinder", point=(1.0, -1.0, 0.5), axis=tuple(axis), radius=0.07, length=0.3)
    vertices, triangles = primitive_mesh(cylinder)
    along = (vertices - cylinder.point) @ axis
    assert np.allclose(np.linalg.norm(vertices - cylinder.point - np.outer(along, axis), axis=1), 0.07)
    assert np.allclose(sorted(set(np.round(along, 9))), [-0.15, 0.15])
    sphere = _primitive("sphere", center=(0.5, 0.2, 1.0), radius=0.25)
    vertices, triangles = primitive_mesh(sphere)
    assert np.allclose(np.linalg.norm(vertices - sphere.center, axis=1), 0.25)
    # closed: every edge is shared by exactly two triangles
    edges = np.sort(np.vstack([triangles[:, [0, 1]], triangles[:, [1, 2]], triangles[:, [2, 0]]]), axis=1)
    assert (np.unique(edges, axis=0, return_counts=True)[1] == 2).all()
    plane = _primitive("plane", normal=(0.0, 0.0, 1.0), offset=-0.7)  # z = 0.7, its box 0.4 x 0.2
    vertices, _ = primitive_mesh(plane)
    assert np.allclose(vertices[:, 2], 0.7)
    assert np.allclose(np.abs(vertices[1:, :2]), [0.2, 0.1])


def test_hypotheses_in_each_of_the_librarys_forms_give_the_same_tags(synthetic):
    derivation = synthetic["derivation"]
    from wba_rules.rules import hypotheses_document

    document = hypotheses_document(derivation, "scene.json")
    key = [(t.primitive_id, t.affordance, t.confidence) for t in affordance_tags(derivation)]
    assert key and key == [(t.primitive_id, t.affordance, t.confidence) for t in affordance_tags(document)]
    assert key == [(t.primitive_id, t.affordance, t.confidence) for t in affordance_tags(document["hypotheses"])]
    assert {t.ruleset for t in affordance_tags(document)} == {"armar3"}
    with pytest.raises(ParameterError, match=r"^hypotheses: record 0: lacks confidence$"):
        affordance_tags([{"primitive_id": "P000", "affordance": "Support"}])


def test_the_kb_gives_the_same_primitives_and_hypotheses(synthetic, report, tmp_path):
    kb_path = tmp_path / "kb.sqlite"
    with KnowledgeBase.open(kb_path) as kb:
        kb.assert_primitives(synthetic["document"])
        derive_into(kb, load_ruleset(ARMAR))
        with warnings.catch_warnings():
            warnings.simplefilter("error")  # the cloud is found: nothing to warn about
            files = report_from_kb(kb, tmp_path / "out")
    assert [p.name for p in files] == ["cloud.png", "primitives.png", "affordances.png", "scene.html"]
    page = (tmp_path / "out" / "scene.html").read_text(encoding="utf-8")
    written = (report[0] / "scene.html").read_text(encoding="utf-8")
    assert _IDS_IN_TABLE.findall(page) == _IDS_IN_TABLE.findall(written) == [
        p.id for p in synthetic["extraction"].primitives]
    for record in synthetic["derivation"].records():  # confidence, belief and status from the KB
        assert (f"{record['affordance']}: confidence {record['confidence']:.2f}, belief {record['confidence']:.2f}, "
                f"hypothesized") in page
    assert "\"name\":\"cloud (" in page  # the cloud was read again from the scene's file
    for path in files[:-1]:
        assert _colours(path.read_bytes()) > 50


def test_a_kb_scene_whose_cloud_is_gone_is_drawn_from_its_surfaces_with_a_warning(synthetic, tmp_path):
    gone = tmp_path / "gone.npy"
    document = dataclasses.replace(synthetic["document"], source={**synthetic["document"].source, "path": str(gone)})
    with KnowledgeBase.open(tmp_path / "kb.sqlite") as kb:
        kb.assert_primitives(document)
        with pytest.warns(WbaWarning, match=r"the scene's cloud '.*gone\.npy' is not there: the primitives are "
                                            r"drawn without it"):
            files = report_from_kb(kb, tmp_path / "out")
    assert [p.name for p in files] == ["primitives.png", "scene.html"]  # no cloud, no hypotheses derived
    page = files[-1].read_text(encoding="utf-8")
    assert "is not there" in page and "\"name\":\"cloud (" not in page
    assert _IDS_IN_TABLE.findall(page) == [p.id for p in document.primitives]
    assert _colours(files[0].read_bytes()) > 50


def test_beliefs_and_statuses_after_validation_are_in_the_report(hypotheses_kb, tmp_path):
    push = max((r for r in belief_rows(hypotheses_kb) if r["affordance"] == "Push"), key=lambda r: r["confidence"])
    observe(hypotheses_kb, push["hypothesis"], Observation("1b", force_n=0.0, source="robot:armar3"))
    after = next(r for r in belief_rows(hypotheses_kb) if r["hypothesis"] == push["hypothesis"])
    assert after["status"] == "validated"
    with pytest.warns(WbaWarning, match="is not there"):  # random primitives: no cloud file
        files = report_from_kb(hypotheses_kb, tmp_path)
    page = files[-1].read_text(encoding="utf-8")
    assert f"Push: confidence {push['confidence']:.2f}, belief {after['belief']:.2f}, validated" in page
    assert len(_IDS_IN_TABLE.findall(page)) == 45
    assert [p.name for p in files] == ["primitives.png", "affordances.png", "scene.html"]


def test_labels_that_are_not_one_per_point_are_refused_before_anything_is_written(synthetic, tmp_path):
    with pytest.raises(ParameterError, match=r"^labels: expected one label per point of the cloud"):
        write_report(tmp_path, cloud=synthetic["cloud"], primitives=synthetic["extraction"].primitives,
                     labels=np.zeros(5, dtype=np.int64))
    assert list(tmp_path.iterdir()) == []


def test_a_cloud_without_the_primitives_inliers_and_hypotheses_on_others_are_warned_of(synthetic, tmp_path):
    points = np.asarray(synthetic["cloud"].points)[:1000]
    primitives = synthetic["extraction"].primitives
    stranger = {"primitive_id": "Z999", "affordance": "Lift", "confidence": 0.5}
    with pytest.warns(WbaWarning) as caught:
        files = write_report(tmp_path, cloud=cloud_from_array(points, source="part.npy"), primitives=primitives,
                             hypotheses=[stranger])
    messages = [str(w.message) for w in caught]
    assert "hypotheses on primitives that are not in the scene are left out: Z999" in messages
    assert any(m.startswith(f"inliers of {len(primitives)} of {len(primitives)} primitives are not points of the "
                            "cloud 'part.npy'") for m in messages), messages
    page = files[-1].read_text(encoding="utf-8")
    assert "is it the cloud they were extracted from?" in page and "Z999" in page


def test_an_output_folder_that_is_a_file_is_refused(synthetic, tmp_path):
    (tmp_path / "a_file").write_text("x")
    with pytest.raises(OutputError, match=r"a_file: is a file, not a folder$"):
        write_report(tmp_path / "a_file", cloud=None, primitives=synthetic["extraction"].primitives)


# ------------------------------------------------------------------------------------------ the command line
@pytest.fixture
def kb_file(synthetic, tmp_path):
    path = tmp_path / "kb.sqlite"
    with KnowledgeBase.open(path) as kb:
        kb.assert_primitives(synthetic["document"])
        derive_into(kb, load_ruleset(ARMAR))
    (tmp_path / "a_file").write_text("x")
    (tmp_path / "out").mkdir()
    return path


def test_wba_report_writes_the_report(kb_file, tmp_path, capsys):
    assert main(["report", "--kb", str(kb_file), "-o", str(tmp_path / "out" / "new")]) == 0
    err = capsys.readouterr().err.strip().splitlines()
    names = ["cloud.png", "primitives.png", "affordances.png", "scene.html"]
    assert err == [f"wrote {tmp_path / 'out' / 'new' / n}" for n in names]


@pytest.mark.parametrize("arguments, message", [
    (["--kb", "<TMP>/missing.sqlite", "-o", "<TMP>/out"], "<TMP>/missing.sqlite: no such knowledge base"),
    (["--kb", "<KB>", "-o", "<TMP>/out", "--scene", "nosuch"],
     r"<KB>: no scene 'nosuch' in the KB \(it has https://w3id\.org/wba-rules/data/scene/[0-9a-f]+\)"),
    (["--kb", "<KB>", "-o", "<TMP>/a_file"], "<TMP>/a_file: is a file, not a folder"),
    (["--kb", "<KB>", "-o", "<TMP>/a_file/report"], "<TMP>/a_file/report: '<TMP>/a_file' is a file, not a folder"),
    (["--kb", "<KB>", "-o", "/proc/wba-report"], "/proc/wba-report: cannot create the folder: .+"),
])
def test_bad_input_is_one_line_exit_2_and_nothing_is_written(kb_file, tmp_path, capsys, arguments, message):
    before = sorted(tmp_path.rglob("*"))
    arguments = [a.replace("<TMP>", str(tmp_path)).replace("<KB>", str(kb_file)) for a in arguments]
    assert main(["report", *arguments]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    expected = message.replace("<TMP>", re.escape(str(tmp_path))).replace("<KB>", re.escape(str(kb_file)))
    assert len(err) == 1 and re.fullmatch(f"wba: error: {expected}", err[0]), err
    assert sorted(tmp_path.rglob("*")) == before
    assert list((tmp_path / "out").iterdir()) == []


def test_the_primitives_own_grasp_points_are_drawn_unless_told_otherwise():
    from wba_rules.perception.primitive import GraspPoint

    plane = Primitive(id="P000", type="plane", area=1.0, centroid=(0.0, 0.0, 0.0), extent=(1.0, 1.0, 0.0),
                      extent_axes=((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)), inlier_count=0,
                      inlier_indices=np.zeros(0, dtype=np.int64), rms=0.001, coverage=1.0, segment=0,
                      normal=(0.0, 0.0, 1.0), offset=0.0,
                      grasp_points=(GraspPoint((0.5, 0.5, 0.0), (-0.7071067811865476, -0.7071067811865476, 0.0)),
                                    GraspPoint((-0.5, 0.5, 0.0), (0.7071067811865476, -0.7071067811865476, 0.0))))
    scene = prepare_scene(None, [plane])
    assert [tuple(g.position) for g in scene.grasps] == [(0.5, 0.5, 0.0), (-0.5, 0.5, 0.0)]
    assert {g.primitive_id for g in scene.grasps} == {"P000"}
    traces = [t for t in scene_figure(scene)["data"] if t.get("name") == "grasp points"]
    assert traces and list(traces[0]["x"]) == [0.5, -0.5]
    assert prepare_scene(None, [plane], grasp_points=()).grasps == ()
