"""A report of one scene, in the spirit of the seed paper's Fig. 3 to 6: images and an interactive 3-D view.

:func:`write_report` writes, into one folder:

* ``cloud.png``: the cloud, in its RGB (or by height);
* ``segments.png``: the segments, one colour each (when segment labels are given);
* ``primitives.png``: each primitive's inliers coloured by type, with its id and the grasp points;
* ``affordances.png``: the affordance hypotheses with their confidence (when hypotheses are given);
* ``scene.html``: one self-contained interactive page (plotly), the primitives as surfaces.

:func:`report_from_kb` makes the same report from a knowledge base: the scene's primitives, the
hypotheses on them with their beliefs, and the cloud read again from the scene's source file.
Images are drawn by matplotlib's Agg renderer (:mod:`wba_rules.report.images`), the page by
plotly (:mod:`wba_rules.report.html`); :mod:`wba_rules.report.scene` prepares what both draw.
"""

from __future__ import annotations

import os
import re
import warnings
from dataclasses import replace
from pathlib import Path
from typing import Any, Iterable

import numpy as np

from wba_rules.errors import KnowledgeBaseError, OutputError, WbaError, WbaWarning
from wba_rules.files import check_writable, write_bytes_safely
from wba_rules.input.cloud import Cloud
from wba_rules.kb.namespace import WBA
from wba_rules.perception.primitive import Primitive
from wba_rules.report.scene import (AffordanceTag, GraspPoint, ReportScene, affordance_tags, cloud_in_world,
                                    prepare_scene, primitive_mesh)

__all__ = ["write_report", "report_from_kb", "cloud_in_world", "affordance_tags", "primitive_mesh",
           "AffordanceTag", "GraspPoint", "ReportScene", "REPORT_FILES"]

REPORT_FILES = ("cloud.png", "segments.png", "primitives.png", "affordances.png", "scene.html")
DEFAULT_TITLE = "wba-rules scene"


# ------------------------------------------------------------------------------------------ the folder
def _check_folder(out_dir: str | Path, names: Iterable[str]) -> Path:
    """OutputError unless ``out_dir`` is, or can be made, a folder whose files ``names`` can be written;
    nothing is left behind."""
    folder = Path(out_dir)
    if not str(out_dir):
        raise OutputError("an empty output folder", source="output")
    if folder.exists():
        if not folder.is_dir():
            raise OutputError("is a file, not a folder", source=str(folder))
        for name in names:
            check_writable(folder / name)  # OutputError names the file: a folder in its place, no permission
        return folder
    ancestor = folder.absolute().parent
    while not ancestor.exists() and ancestor != ancestor.parent:
        ancestor = ancestor.parent
    if not ancestor.is_dir():
        raise OutputError(f"{str(ancestor)!r} is a file, not a folder", source=str(folder))
    if not os.access(ancestor, os.W_OK | os.X_OK):
        raise OutputError(f"cannot create the folder: {str(ancestor)!r} is not writable", source=str(folder))
    return folder


def _write(folder: Path, scene: ReportScene, *, segments: bool, affordances: bool) -> list[Path]:
    """Render every file in memory, then write them: a failed drawing leaves the folder as it was."""
    from wba_rules.report import html, images

    rendered: dict[str, bytes] = {}
    if scene.has_cloud:
        rendered["cloud.png"] = images.cloud_image(scene)
        if segments:
            rendered["segments.png"] = images.segments_image(scene)
    rendered["primitives.png"] = images.primitives_image(scene)
    if affordances:
        rendered["affordances.png"] = images.affordances_image(scene)
    rendered["scene.html"] = html.scene_html(scene).encode("utf-8")
    _check_folder(folder, rendered)
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(f"cannot create the folder: {exc.strerror}", source=str(folder)) from None
    for name in rendered:
        check_writable(folder / name)  # before the first write
    written = []
    for name, data in rendered.items():
        write_bytes_safely(folder / name, data)
        written.append(folder / name)
    return written


def write_report(out_dir: str | Path, *, cloud: Cloud | None, primitives: Iterable[Primitive],
                 hypotheses: Any = None, labels: Any = None, grasp_points: Iterable[Any] | None = None,
                 title: str = DEFAULT_TITLE) -> list[Path]:
    """Write the images and the interactive page of one scene into ``out_dir``.

    Parameters
    ----------
    out_dir : str or Path
        The folder; created (with its parents) when missing. It is checked before anything is
        drawn, and every file is drawn before the first one is written.
    cloud : Cloud or None
        The scene's points in the world frame (z up), e.g. ``cloud_in_world(extraction.cloud,
        extraction.frame.world_from_input)`` (:func:`cloud_in_world`); the primitives' inlier
        indices index its file's points (``cloud.source_indices``). None draws each primitive
        as its surface, and writes no ``cloud.png``.
    primitives : iterable of Primitive
        In the world frame, as :func:`~wba_rules.perception.extract_primitives` gives them.
    hypotheses : optional
        A :class:`~wba_rules.rules.Derivation`, a hypotheses document, its records, or
        :func:`~wba_rules.validation.ledger.belief_rows` (see :func:`affordance_tags`); writes
        ``affordances.png`` (also when empty) and puts them in the page.
    labels : (N,) int array, optional
        A segment per point of the cloud, or per point of its file (as ``wba segment -o
        FILE.npy`` writes them); -1 for none. Writes ``segments.png``.
    grasp_points : iterable of (primitive_id, position, approach), optional
        Default: the primitives' own grasp points (:mod:`wba_rules.perception.grasp`); ``()`` for none.
        Positions (3,) and approach directions (3,) or None, world frame, metres: drawn as
        black dots (and a 5 cm line along the approach).
    title : str
        The page's title and the images' headings.

    Returns
    -------
    list of Path
        The files written, in the order of :data:`REPORT_FILES`.

    Raises
    ------
    OutputError
        The folder is a file, or it, or a file in it, cannot be written.
    ParameterError
        Inputs of the wrong kind or shape (labels not one per point, a bad grasp point).

    Warns
    -----
    WbaWarning
        When inliers of primitives are not points of the cloud, or hypotheses are on
        primitives not given; the page's notes say so too.
    """
    names = [n for n, wanted in zip(REPORT_FILES, (cloud is not None, labels is not None, True,
                                                   hypotheses is not None, True)) if wanted]
    folder = _check_folder(out_dir, names)
    scene = prepare_scene(cloud, primitives, hypotheses=hypotheses, labels=labels, grasp_points=grasp_points,
                          title=title)
    return _write(folder, scene, segments=labels is not None, affordances=hypotheses is not None)


# ------------------------------------------------------------------------------------------ from a KB
# One pattern a query: the embedded store answers each without rdflib's OPTIONAL joins (one query with four
# OPTIONALs took 4 s on the dining room's 250 hypotheses), and the values are joined here.
_HYPOTHESES_QUERY = """SELECT ?h ?pid ?type ?confidence WHERE {
  ?primitive wba:inScene SCENE ; wba:primitiveId ?pid .
  ?h wba:onPrimitive ?primitive ; a ?type ; wba:confidence ?confidence .
}"""
_HYPOTHESIS_VALUES = {
    "rule": "?h wba:derivedByRule ?r . ?r wba:ruleName ?value",
    "belief": "?h wba:belief ?value",
    "status": "?h wba:hasStatus ?value",
    "ruleset": "?h wba:derivedWithRuleset ?set . ?set rdfs:label ?value",
}


def _kb_hypotheses(kb, scene_iri) -> list[dict[str, Any]]:
    """The hypotheses on the scene's primitives, one record each (its affordance the most specific type)."""
    from rdflib import URIRef

    from wba_rules.rules.ruleset import AFFORDANCES

    scene = URIRef(str(scene_iri)).n3()  # an IRI the KB gave: written into the text, which keeps the queries native
    hypothesis_class = str(WBA.AffordanceHypothesis)
    found: dict[str, list] = {}
    for h, pid, kind, confidence in kb.query(_HYPOTHESES_QUERY.replace("SCENE", scene), source="report").rows:
        found.setdefault(str(h), [str(pid), float(confidence), set()])[2].add(str(kind))
    values: dict[str, dict[str, Any]] = {name: {} for name in _HYPOTHESIS_VALUES}
    for name, pattern in _HYPOTHESIS_VALUES.items():
        text = f"SELECT ?h ?value WHERE {{ ?primitive wba:inScene {scene} . ?h wba:onPrimitive ?primitive . {pattern} }}"
        for h, value in kb.query(text, source="report").rows:
            values[name].setdefault(str(h), value)
    records = []
    for h in sorted(found):
        pid, confidence, types = found[h]
        if hypothesis_class not in types:
            continue
        types = sorted(types - {hypothesis_class})
        belief = values["belief"].get(h)
        record = {"hypothesis": h, "primitive_id": pid, "rule": values["rule"].get(h), "confidence": confidence,
                  "belief": None if belief is None else float(belief), "status": values["status"].get(h),
                  "ruleset": values["ruleset"].get(h)}
        # a reasoned KB also holds the superclasses: the ontology's affordances, or a ruleset's own, come first
        known = [t for t in types if re.split(r"[#/]", t)[-1] in AFFORDANCES or "/affordance/" in t]
        record["affordance"] = sorted(known or types, key=lambda t: ("/affordance/" not in t, t))[0]
        records.append(record)
    return records


def _source_cloud(document, kb_location: str) -> tuple[Cloud | None, str | None, Any]:
    """The scene's cloud read again from its source file, in the world frame, or None and why not; and
    each point's segment when the file keeps them (a PLY's ``segment`` property, as wba pipeline writes)."""
    from wba_rules.input import load_cloud

    source = document.source or {}
    path = source.get("path")
    if not path:
        return None, "the scene records no source file: the primitives are drawn without their cloud", None
    candidates = [Path(path)]
    if not Path(path).is_absolute() and kb_location not in ("", ":memory:") and "://" not in kb_location:
        candidates.append(Path(kb_location).parent / path)
    found = next((c for c in candidates if c.is_file()), None)
    if found is None:
        return None, f"the scene's cloud {path!r} is not there: the primitives are drawn without it", None
    try:
        cloud = load_cloud(found, units=source.get("units") or "m")
    except WbaError as exc:
        return None, f"cannot read the scene's cloud ({exc}): the primitives are drawn without it", None
    expected = source.get("points")
    if expected is not None and int(expected) != cloud.n_source_points:
        return None, (f"the scene's cloud {str(found)!r} has {cloud.n_source_points} points, the scene was extracted "
                      f"from {expected}: it changed, so the primitives are drawn without it"), None
    labels = None
    if found.suffix.lower() == ".ply":
        from wba_rules.input.ply import read_vertex_property

        labels = read_vertex_property(found, "segment")
    return cloud_in_world(cloud, document.world_from_input), None, labels


def report_from_kb(kb, out_dir: str | Path, *, scene: str | None = None) -> list[Path]:
    """Write the report of a scene held in a knowledge base (see :func:`write_report`).

    Parameters
    ----------
    kb : KnowledgeBase, RemoteKnowledgeBase, str or Path
        An open store, or the path of an existing KB file (opened and closed here; never created).
    out_dir : str or Path
    scene : str, optional
        The scene's IRI or its key; needed when the KB holds several.

    Returns
    -------
    list of Path
        The files written. ``segments.png`` is among them only when the scene's source file keeps
        each point's segment (the PLY ``wba pipeline`` writes): the KB keeps which segment each
        primitive came from, not the segment of every point.

    Raises
    ------
    KnowledgeBaseError
        No such KB file, no such scene (the message lists the scenes), several scenes and none
        given, or a scene that lacks the facts of a primitives document.
    OutputError
        As :func:`write_report`; checked before the cloud is read.

    Warns
    -----
    WbaWarning
        When the scene's source file is gone, unreadable or changed: the primitives are then
        drawn as their surfaces, and the page says so.
    """
    if isinstance(kb, (str, Path)):
        from wba_rules.kb import KnowledgeBase

        path = Path(kb)
        if not path.is_file() or path.stat().st_size == 0:
            raise KnowledgeBaseError("no such knowledge base" if not path.exists() else "not a knowledge base file",
                                     source=str(kb))
        with KnowledgeBase.open(path) as store:
            return report_from_kb(store, out_dir, scene=scene)
    document = kb.document(scene)  # KnowledgeBaseError for no such scene, listing the scenes
    scene_iri = kb.resolve_scene(scene if scene is not None else kb.scenes()[0])
    folder = _check_folder(out_dir, REPORT_FILES)
    records = _kb_hypotheses(kb, scene_iri)
    cloud, problem, labels = _source_cloud(document, getattr(kb, "location", ""))
    notes = []
    if problem:
        warnings.warn(problem, WbaWarning, stacklevel=2)
        notes.append(problem)
    key = str(scene_iri).rsplit("/", 1)[-1]
    source = (document.source or {}).get("path")
    title = f"{Path(source).name} (scene {key})" if source else f"scene {key}"
    report = prepare_scene(cloud, document.primitives, hypotheses=records or None, title=title, notes=notes,
                           labels=labels)
    # the view comes from the sensor's side: the document's sensor position is in the world frame
    report = replace(report, sensor=np.asarray(document.sensor_position, dtype=np.float64))
    return _write(folder, report, segments=labels is not None, affordances=bool(records))
