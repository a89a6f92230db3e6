"""Writers for test files in the formats the loader reads."""

from __future__ import annotations

import copy
import functools
import importlib.util
import sys
from pathlib import Path

import numpy as np


def write_pcd(path: Path, points: np.ndarray, *, data: str = "binary", width: int | None = None,
              height: int = 1, rgb: np.ndarray | None = None) -> Path:
    """A PCD v0.7 file with float32 x y z (and packed rgb), ascii or binary."""
    points = np.asarray(points, dtype=np.float32)
    fields = ["x", "y", "z"] + (["rgb"] if rgb is not None else [])
    width = width or len(points)
    header = ["# .PCD v0.7", "VERSION 0.7", "FIELDS " + " ".join(fields), "SIZE " + " ".join(["4"] * len(fields)),
              "TYPE " + " ".join(["F"] * len(fields)), "COUNT " + " ".join(["1"] * len(fields)),
              f"WIDTH {width}", f"HEIGHT {height}", "VIEWPOINT 0 0 0 1 0 0 0", f"POINTS {len(points)}",
              f"DATA {data}"]
    table = np.zeros(len(points), dtype=[(f, "<f4") for f in fields])
    for k, name in enumerate("xyz"):
        table[name] = points[:, k]
    if rgb is not None:
        packed = (rgb[:, 0].astype(np.uint32) << 16) | (rgb[:, 1].astype(np.uint32) << 8) | rgb[:, 2].astype(np.uint32)
        table["rgb"] = packed.view(np.float32)
    with open(path, "wb") as f:
        f.write(("\n".join(header) + "\n").encode())
        if data == "binary":
            f.write(table.tobytes())
        else:
            for row in table:
                f.write((" ".join(repr(float(v)) for v in row) + "\n").encode())
    return path


def write_ply(path: Path, points: np.ndarray, *, binary: bool = True) -> Path:
    points = np.asarray(points, dtype=np.float32)
    fmt = "binary_little_endian" if binary else "ascii"
    header = f"ply\nformat {fmt} 1.0\nelement vertex {len(points)}\nproperty float x\nproperty float y\n" \
             "property float z\nend_header\n"
    with open(path, "wb") as f:
        f.write(header.encode())
        if binary:
            f.write(points.astype("<f4").tobytes())
        else:
            for p in points:
                f.write(" ".join(repr(float(v)) for v in p).encode() + b"\n")
    return path


def plane_points(rng: np.random.Generator, n: int = 2000, noise: float = 0.001) -> np.ndarray:
    xy = rng.uniform(-0.5, 0.5, size=(n, 2))
    return np.column_stack([xy, rng.normal(0, noise, n) + 1.0])


def synthetic_document(seed: int, spacing_m: float = 0.01):
    """The primitives document of a synthetic scene (world frame given), for KB tests.

    Extracted once per test process for each scene: the extraction is seeded, and the KB, rules and
    validation tests take its document as data (a hundred of them, through :func:`random_document` too).
    Each call gets its own copy, so a test that changes one changes no other test's.
    """
    return copy.deepcopy(_synthetic_document(int(seed), float(spacing_m)))


@functools.lru_cache(maxsize=None)
def _synthetic_document(seed: int, spacing_m: float):
    from wba_rules import extract_primitives
    from wba_rules.input import cloud_from_array, world_frame
    from wba_rules.perception.records import PrimitivesDocument
    from wba_rules.perception.synthetic import make_scene

    scene = make_scene(seed, noise_m=0.002, spacing_m=spacing_m)
    cloud = cloud_from_array(scene.points, sensor_origin=scene.sensor, source="scene.xyz")
    extraction = extract_primitives(cloud, frame=world_frame(cloud, up=[0, 0, 1]), rng=0)
    return PrimitivesDocument.from_extraction(extraction)


def many_primitives(size: int, seed: int = 0):
    """A document of ``size`` primitives: copies of a synthetic scene's, with distinct ids and sizes."""
    import dataclasses

    base = synthetic_document(0, spacing_m=0.02)
    rng = np.random.default_rng(seed)
    primitives = []
    for k in range(size):
        p = base.primitives[k % len(base.primitives)]
        scale = float(rng.uniform(0.5, 1.5))
        # without grasp points: they would not fit the scaled radius, and the KB benchmarks measure the
        # primitives' own facts (16 grasp points of 9 facts each would make ten times as many)
        changes = {"id": f"P{k:06d}", "area": p.area * scale, "grasp_points": ()}
        if p.radius is not None:
            changes["radius"] = p.radius * scale
        primitives.append(dataclasses.replace(p, **changes))
    return dataclasses.replace(base, primitives=tuple(primitives))


def random_document(seed: int, size: int):
    """A document of ``size`` primitives with random geometry spread across the rulesets' thresholds."""
    import dataclasses

    from wba_rules.perception.primitive import Primitive

    base = synthetic_document(0, spacing_m=0.02)
    rng = np.random.default_rng(seed)

    def unit_with_z(z):
        phi = rng.uniform(0, 2 * np.pi)
        r = np.sqrt(max(0.0, 1 - z * z))
        return (float(r * np.cos(phi)), float(r * np.sin(phi)), float(z))

    primitives = []
    for k in range(size):
        kind = ("plane", "cylinder", "sphere")[k % 3]
        extent = tuple(sorted(np.exp(rng.uniform(np.log(0.01), np.log(2.0), 3)).tolist(), reverse=True))
        model = {}
        if kind == "plane":
            model = {"normal": unit_with_z(rng.uniform(-1, 1)), "offset": float(rng.uniform(-2, 2))}
        elif kind == "cylinder":
            model = {"point": tuple(rng.uniform(-2, 2, 3).tolist()), "axis": unit_with_z(rng.uniform(0, 1)),
                     "radius": float(np.exp(rng.uniform(np.log(0.005), np.log(0.5)))),
                     "length": float(rng.uniform(0.01, 1.5))}
        else:
            model = {"center": tuple(rng.uniform(-2, 2, 3).tolist()),
                     "radius": float(np.exp(rng.uniform(np.log(0.005), np.log(0.5))))}
        primitives.append(Primitive(
            id=f"R{k:05d}", type=kind, area=float(np.exp(rng.uniform(np.log(1e-3), np.log(3.0)))),
            centroid=tuple(rng.uniform(-2, 2, 3).tolist()), extent=extent,
            extent_axes=((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)), inlier_count=int(rng.integers(50, 5000)),
            inlier_indices=np.arange(3, dtype=np.int64), rms=float(rng.uniform(0, 0.03)),
            expected_rms=float(np.random.default_rng([seed, k]).uniform(0, 0.01)),  # own stream: rng's draws as before
            coverage=float(rng.uniform(0, 1)), segment=0, **model))
    return dataclasses.replace(base, primitives=tuple(primitives), source={"path": f"random-{seed}.xyz"})


def sparql_only(kb):
    """``kb`` behind the generic FactStore: every read through ``kb.query``, as a remote store reads.

    The embedded store overrides some reads (``primitives``, the facts of ``document``) with its own
    table reads; this view runs the generic SPARQL versions on the same facts, so both can be compared.
    """
    from wba_rules.kb.base import FactStore

    class SparqlOnly(FactStore):
        location = kb.location

        def query(self, text, bindings=None, *, source="query"):
            return kb.query(text, bindings, source=source)

        def update(self, text, bindings=None, *, source="update"):
            kb.update(text, bindings, source=source)

        def replace_derived(self, ruleset, scenes, facts, described):
            kb.replace_derived(ruleset, scenes, facts, described)

        def align(self, name):
            return kb.align(name)

    return SparqlOnly()


def own_parse_caches(patch, maxsize: int | None = 256, names=("_prepared_query", "_prepared_update")) -> None:
    """Give ``wba_rules.kb.sparql`` empty caches of parses of their own through ``patch`` (a pytest
    MonkeyPatch), so that the worker's caches are back, whole, when it undoes: a test that counts parses
    needs an empty one, and one that parses more texts than the library keeps can keep them all (None)."""
    from wba_rules.kb import sparql

    for name in names:
        patch.setattr(sparql, name, functools.lru_cache(maxsize=maxsize)(getattr(sparql, name).__wrapped__))


def absolute_extends(text: str) -> str:
    """A shipped robot ruleset's text, extending its parent by absolute path, to be written elsewhere."""
    from tests.conftest import REPO

    return text.replace("extends: refinements.yaml", f"extends: {REPO / 'rulesets' / 'refinements.yaml'}")


def random_primitive_table(rng: np.random.Generator, kinds: np.ndarray, scene: str, ids: list[str], *,
                           centroid_m: tuple[float, float] = (-0.5, 2.0), extent_max_m: float = 3.0,
                           radius_max_m: float = 0.6, length_max_m: float = 2.0,
                           area_max_m2: float = 5.0) -> dict[str, np.ndarray]:
    """The engine's columns of random primitives of the shapes ``kinds``, in ``scene``, named ``ids``.

    Sizes are log-uniform up to the maxima given (extent from 1 cm, radius from 5 mm, area from
    10 cm^2), so that every threshold of a ruleset scaled to a body falls inside the spread.
    """
    size = len(kinds)

    def unit_vectors(z):
        phi = rng.uniform(0, 2 * np.pi, size)
        r = np.sqrt(1 - z * z)
        return np.column_stack([r * np.cos(phi), r * np.sin(phi), z])

    nan3 = np.full((size, 3), np.nan)
    plane, cylinder, sphere = (kinds == k for k in ("plane", "cylinder", "sphere"))
    return {"iri": np.array([f"{scene}/{i}" for i in ids], dtype=object), "scene": np.full(size, scene, dtype=object),
            "id": np.array(ids, dtype=object), "type": kinds,
            "normal": np.where(plane[:, None], unit_vectors(rng.uniform(-1, 1, size)), nan3),
            "axis": np.where(cylinder[:, None], unit_vectors(rng.uniform(0, 1, size)), nan3),
            "point": nan3, "center": nan3, "centroid": rng.uniform(*centroid_m, (size, 3)),
            "extent": -np.sort(-np.exp(rng.uniform(np.log(0.01), np.log(extent_max_m), (size, 3))), axis=1),
            "offset": np.where(plane, 0.0, np.nan),
            "radius": np.where(cylinder | sphere, np.exp(rng.uniform(np.log(0.005), np.log(radius_max_m), size)),
                               np.nan),
            "length": np.where(cylinder, rng.uniform(0.01, length_max_m, size), np.nan),
            "area": np.exp(rng.uniform(np.log(1e-3), np.log(area_max_m2), size)), "rms": rng.uniform(0, 0.03, size),
            "coverage": rng.uniform(0, 1, size)}


def load_benchmark(name: str):
    """The module of ``benchmarks/NAME.py``, loaded with that folder on the path for its own imports."""
    folder = Path(__file__).resolve().parents[1] / "benchmarks"
    sys.path.insert(0, str(folder))
    try:
        spec = importlib.util.spec_from_file_location(f"{name}_benchmark", folder / f"{name}.py")
        module = importlib.util.module_from_spec(spec)
        sys.modules[spec.name] = module  # its dataclasses look their module up there
        spec.loader.exec_module(module)
        return module
    finally:
        sys.path.remove(str(folder))
