"""The wba-rules ontology's vocabulary as a closed namespace: a misspelt term fails at once.

Generated from ``ontology/wba.ttl``; ``tests/unit/test_ontology.py`` checks that the two agree.
"""

from __future__ import annotations

from rdflib import URIRef
from rdflib.namespace import DefinedNamespace, Namespace

__all__ = ["WBA", "ONTOLOGY_IRI", "ONTOLOGY_VERSION_IRI", "ONTOLOGY_VERSION", "DATA", "PREFIXES", "ALIGNMENTS"]

ONTOLOGY_IRI = "https://w3id.org/wba-rules/ontology"
ONTOLOGY_VERSION = "0.4.0"
ONTOLOGY_VERSION_IRI = f"{ONTOLOGY_IRI}/{ONTOLOGY_VERSION}"
# Alignment modules shipped in ontology/: name -> (ontology IRI, file name).
ALIGNMENTS = {"soma": (f"{ONTOLOGY_IRI}/soma-alignment", "wba-soma.ttl")}
# Individuals asserted by wba-rules (scenes, primitives, hypotheses) live under this namespace.
DATA = Namespace("https://w3id.org/wba-rules/data/")


class WBA(DefinedNamespace):
    """Terms of ``https://w3id.org/wba-rules/ontology#``."""

    _NS = Namespace("https://w3id.org/wba-rules/ontology#")
    _fail = True

    Affordance: URIRef
    AffordanceHypothesis: URIRef
    BasePlacement: URIRef
    Cylinder: URIRef
    Derivation: URIRef
    EnvironmentalPrimitive: URIRef
    Grasp: URIRef
    GraspPoint: URIRef
    Hold: URIRef
    HypothesisStatus: URIRef
    Lean: URIRef
    Lift: URIRef
    ObjectActionComplex: URIRef
    Plane: URIRef
    Push: URIRef
    Robot: URIRef
    Rule: URIRef
    Ruleset: URIRef
    Scene: URIRef
    Sphere: URIRef
    Support: URIRef
    ValidationObservation: URIRef
    ValidationStrategy: URIRef
    actsOn: URIRef
    appliedForceN: URIRef
    basePose: URIRef
    baseX: URIRef
    baseY: URIRef
    baseYaw: URIRef
    approachX: URIRef
    approachY: URIRef
    approachZ: URIRef
    area: URIRef
    axisX: URIRef
    axisY: URIRef
    axisZ: URIRef
    belief: URIRef
    beliefAfter: URIRef
    beliefBefore: URIRef
    beliefModel: URIRef
    byRobot: URIRef
    centerX: URIRef
    centerY: URIRef
    centerZ: URIRef
    centroidX: URIRef
    centroidY: URIRef
    centroidZ: URIRef
    confidence: URIRef
    confirms: URIRef
    conflict: URIRef
    contactPoint: URIRef
    coverage: URIRef
    derivedByRule: URIRef
    derivedWithRuleset: URIRef
    displacementM: URIRef
    durationS: URIRef
    executionParameters: URIRef
    expectedRms: URIRef
    explanation: URIRef
    extentAxes: URIRef
    extentMajor: URIRef
    extentMiddle: URIRef
    extentMinor: URIRef
    extractionParameters: URIRef
    extractionSeed: URIRef
    forRobot: URIRef
    forceDirection: URIRef
    frameDetail: URIRef
    generator: URIRef
    graspIndex: URIRef
    graspPointOf: URIRef
    hasStatus: URIRef
    hypothesized: URIRef
    inRuleset: URIRef
    inScene: URIRef
    inlierCount: URIRef
    inlierRanges: URIRef
    instantiates: URIRef
    length: URIRef
    measuredForceN: URIRef
    normalX: URIRef
    normalY: URIRef
    normalZ: URIRef
    oacAction: URIRef
    observes: URIRef
    offset: URIRef
    omittedKeys: URIRef
    onPrimitive: URIRef
    placementFor: URIRef
    placementJoints: URIRef
    placementScore: URIRef
    plausibility: URIRef
    pointX: URIRef
    pointY: URIRef
    pointZ: URIRef
    positionX: URIRef
    positionY: URIRef
    positionZ: URIRef
    preconditions: URIRef
    predictedEffect: URIRef
    primitiveId: URIRef
    primitiveIndex: URIRef
    radius: URIRef
    rejected: URIRef
    robotModel: URIRef
    reliability: URIRef
    rms: URIRef
    ruleForceThresholdN: URIRef
    ruleName: URIRef
    rulesetDigest: URIRef
    rulesetVersion: URIRef
    segment: URIRef
    sensorX: URIRef
    sensorY: URIRef
    sensorZ: URIRef
    skippedSegments: URIRef
    sourceHeight: URIRef
    sourcePath: URIRef
    sourcePoints: URIRef
    sourceUnits: URIRef
    sourceValidPoints: URIRef
    sourceWidth: URIRef
    strategy1a: URIRef
    strategy1b: URIRef
    strategy2a: URIRef
    strategy2b: URIRef
    strategy3: URIRef
    supportProbability: URIRef
    thresholdDisplacementM: URIRef
    thresholdForceN: URIRef
    upInInput: URIRef
    upMethod: URIRef
    usedStrategy: URIRef
    validated: URIRef
    validatedBy: URIRef
    voxelCount: URIRef
    worldFromInput: URIRef


PREFIXES = {
    "wba": str(WBA._NS),
    "wbad": str(DATA),
    "rdf": "http://www.w3.org/1999/02/22-rdf-syntax-ns#",
    "rdfs": "http://www.w3.org/2000/01/rdf-schema#",
    "owl": "http://www.w3.org/2002/07/owl#",
    "xsd": "http://www.w3.org/2001/XMLSchema#",
    "prov": "http://www.w3.org/ns/prov#",
    "soma": "http://www.ease-crc.org/ont/SOMA.owl#",  # for the SOMA alignment (ontology/wba-soma.ttl)
    "dul": "http://www.ontologydesignpatterns.org/ont/dul/DUL.owl#",
}
