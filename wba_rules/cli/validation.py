"""``wba observe`` and ``wba beliefs``: validation observations into a KB, and the beliefs they leave."""

from __future__ import annotations

import argparse
import json

from wba_rules.cli.output import info, print_rows

__all__ = ["register"]

BELIEF_FORMATS = ("table", "csv", "json")
# Observation fields -> the options that set them, for the messages.
_OPTIONS = {"force_n": "--force-n", "applied_force_n": "--applied-force-n", "displacement_m": "--displacement-m",
            "duration_s": "--duration-s", "time": "--time", "source": "--source"}


def register(commands) -> None:
    from wba_rules.validation import BELIEF_MODELS, SOURCE_KINDS, STATUSES, STRATEGIES

    observe = commands.add_parser(
        "observe", help="record a validation observation and update the hypothesis' belief",
        description="Record what a validation strategy measured on a hypothesis (its IRI, as wba beliefs lists "
        "them), update its belief and status, and print them before and after. Nothing is written when the "
        "hypothesis, a reading or the strategy is refused (exit 2).")
    observe.add_argument("hypothesis", help="the hypothesis' IRI")
    observe.add_argument("--kb", required=True)
    observe.add_argument("--strategy", required=True, choices=list(STRATEGIES),
                         help="the seed paper's strategy: 1a/2a must resist, 1b/2b must give way, 3 must move")
    observe.add_argument("--force-n", type=float, default=None, metavar="F",
                         help="the resistance measured along the tested direction, in newtons (1a-2b)")
    observe.add_argument("--displacement-m", type=float, default=None, metavar="D",
                         help="how far the primitive moved, perceived before and after (strategy 3)")
    observe.add_argument("--direction", default=None, metavar="X,Y,Z", help="the tested direction, world frame")
    observe.add_argument("--applied-force-n", type=float, default=None, metavar="A",
                         help="the magnitude of the force applied along the direction")
    observe.add_argument("--contact", default=None, metavar="X,Y,Z", help="the contact point, world frame, metres")
    observe.add_argument("--base", default=None, metavar="X,Y,YAW", help="where the robot's base stood: x, y (world "
                         "frame, metres) and yaw (radians); the OAC of a hypothesis it validates acts from there")
    observe.add_argument("--duration-s", type=float, default=None, metavar="T")
    observe.add_argument("--time", default=None, metavar="ISO", help="when it started, ISO 8601 with a time zone "
                         "(default: now)")
    observe.add_argument("--source", default="person", metavar="KIND[:NAME]",
                         help=f"who ran it: {', '.join(SOURCE_KINDS)}, optionally with a name (default person)")
    observe.add_argument("--model", default=None, choices=list(BELIEF_MODELS),
                         help="belief model (default: the hypothesis' own, else bayes)")
    observe.add_argument("--format", dest="result_format", default="table", choices=("table", "json"))
    observe.set_defaults(handler=_observe)

    validate = commands.add_parser("validate", help="plan validation: which hypothesis to test next, and how")
    actions = validate.add_subparsers(dest="action", required=True, metavar="ACTION")
    nxt = actions.add_parser("next", help="rank (hypothesis, strategy) pairs by expected information gain per cost",
                             description="Rank the open hypotheses' (hypothesis, strategy) pairs by the expected "
                             "information gain of a test (bits) per unit of cost: touch 1, grasp 2, push and watch "
                             "3, plus 0.5 a metre from the robot to the primitive.")
    nxt.add_argument("--kb", required=True)
    nxt.add_argument("--robot", default=None, metavar="X,Y,Z",
                     help="where the robot is, world frame (default: the scene's sensor position)")
    nxt.add_argument("--limit", type=int, default=10, metavar="N", help="the best N (default 10; 0 for all)")
    nxt.add_argument("--format", dest="result_format", default="table", choices=BELIEF_FORMATS)
    nxt.set_defaults(handler=_validate_next)

    oac = commands.add_parser("oac", help="the OACs of validated affordances: list, show, export")
    oac_actions = oac.add_subparsers(dest="action", required=True, metavar="ACTION")
    oac_list = oac_actions.add_parser("list", help="every OAC, one line each (json: the records)")
    oac_list.add_argument("--kb", required=True)
    oac_list.add_argument("--format", dest="result_format", default="table", choices=("table", "json"))
    oac_list.set_defaults(handler=_oac_list)
    oac_show = oac_actions.add_parser("show", help="one OAC whole: parameters, preconditions, effect")
    oac_show.add_argument("oac", help="the OAC's IRI, or its hypothesis' IRI")
    oac_show.add_argument("--kb", required=True)
    oac_show.add_argument("--format", dest="result_format", default="table", choices=("table", "json"))
    oac_show.set_defaults(handler=_oac_show)
    oac_export = oac_actions.add_parser("export", help="write the versioned OAC document for robot controllers")
    oac_export.add_argument("--kb", required=True)
    oac_export.add_argument("-o", "--output", default="-", metavar="FILE", help="default: stdout")
    oac_export.add_argument("--format", dest="result_format", default="json", choices=("json",))
    oac_export.set_defaults(handler=_oac_export)

    beliefs = commands.add_parser("beliefs", help="the hypotheses with their beliefs and statuses",
                                  description="List the KB's hypotheses with confidence, belief, status and the "
                                  "number of observations.")
    beliefs.add_argument("--kb", required=True)
    beliefs.add_argument("--status", default=None, choices=list(STATUSES))
    beliefs.add_argument("--format", dest="result_format", default="table", choices=BELIEF_FORMATS)
    beliefs.set_defaults(handler=_beliefs)


def _vector(text: str | None, option: str):
    from wba_rules.cli.common import parse_sensor
    from wba_rules.errors import ParameterError

    if text is None:
        return None
    try:
        return tuple(parse_sensor(text))
    except ParameterError as exc:
        raise ParameterError(exc.message, source=option) from None


def _observe(args: argparse.Namespace) -> int:
    from wba_rules.cli.kb import _open_store
    from wba_rules.validation import Observation, observe

    from wba_rules.errors import ObservationError

    try:  # checked before the KB is opened
        observation = Observation(args.strategy, force_n=args.force_n,
                                  direction=_vector(args.direction, "--direction"),
                                  applied_force_n=args.applied_force_n, displacement_m=args.displacement_m,
                                  contact_point=_vector(args.contact, "--contact"),
                                  base_pose=_vector(args.base, "--base"), duration_s=args.duration_s,
                                  time=args.time, source=args.source).checked("observe")
    except ObservationError as exc:
        message = exc.message
        for field, option in _OPTIONS.items():
            message = message.replace(f"({field})", f"({option})").replace(f"{field} must", f"{option} must")
        raise ObservationError(message, source="observe") from None
    with _open_store(args) as kb:
        update = observe(kb, args.hypothesis, observation, model=args.model)
    if args.result_format == "json":
        print(json.dumps({"hypothesis": update.hypothesis, "observation": update.observation,
                          "model": update.model, "support": update.evidence.support,
                          "reliability": update.evidence.reliability, "belief_before": update.before,
                          "belief_after": update.after.belief, "plausibility": update.after.plausibility,
                          "conflict": update.after.conflict, "status_before": update.status_before,
                          "status": update.status}, indent=1))
        return 0
    print(f"{update.hypothesis}\n  strategy {args.strategy}: support {update.evidence.support:.3f} "
          f"(reliability {update.evidence.reliability:g}), {update.model}")
    print(f"  belief {update.before:.4f} -> {update.after.belief:.4f}"
          + (f" (plausibility {update.after.plausibility:.4f}, conflict {update.after.conflict:.4f})"
             if update.model != "bayes" else ""))
    print(f"  status {update.status_before} -> {update.status}")
    info(f"recorded {update.observation}")
    return 0


def _beliefs(args: argparse.Namespace) -> int:
    from wba_rules.cli.kb import _open_store
    from wba_rules.validation import belief_rows

    with _open_store(args) as kb:
        rows = belief_rows(kb, args.status)
    if args.result_format == "json":
        print(json.dumps(rows, indent=1))
        return 0
    columns = ["hypothesis", "primitive", "affordance", "rule", "confidence", "belief", "status", "observations"]
    if args.result_format == "table":
        table = [[r["primitive"], r["affordance"], r["rule"], f"{r['confidence']:.3f}", f"{r['belief']:.3f}",
                  r["status"], r["observations"]] for r in rows]
        print_rows(columns[1:], table, "table")
        info(f"{len(rows)} hypotheses; full IRIs with --format csv or json")
    else:
        print_rows(columns, [[r[c] for c in columns] for r in rows], "csv")
    return 0


def _validate_next(args: argparse.Namespace) -> int:
    from wba_rules.cli.kb import _open_store
    from wba_rules.errors import ParameterError
    from wba_rules.validation.planning import next_validations

    if args.limit < 0:
        raise ParameterError(f"must be >= 0, got {args.limit}", source="--limit")
    robot = _vector(args.robot, "--robot")
    with _open_store(args) as kb:
        ranked = next_validations(kb, robot, limit=args.limit or None)
    if args.result_format == "json":
        print(json.dumps([c.to_json() for c in ranked], indent=1))
        return 0
    columns = ["hypothesis", "primitive", "affordance", "ruleset", "strategy", "belief", "gain_bits", "cost",
               "gain_per_cost"]
    if args.result_format == "csv":
        print_rows(columns, [[c.to_json()[k] for k in columns] for c in ranked], "csv")
        return 0
    print_rows(["rank", *columns[1:]], [[k + 1, c.primitive, c.affordance, c.ruleset, c.strategy, f"{c.belief:.3f}",
                                         f"{c.gain_bits:.3f}", f"{c.cost:.2f}", f"{c.score:.3f}"]
                                        for k, c in enumerate(ranked)], "table")
    info(f"{len(ranked)} candidates; full IRIs with --format csv or json")
    return 0


def _vector_text(v) -> str:
    return "(" + ", ".join(f"{x:.3f}" for x in v) + ")"


def _oac_list(args: argparse.Namespace) -> int:
    from wba_rules.cli.kb import _open_store
    from wba_rules.validation.oacs import list_oacs

    with _open_store(args) as kb:
        oacs = list_oacs(kb)
    if args.result_format == "json":
        print(json.dumps(oacs, indent=1))
        return 0
    rows = [[o["primitive_id"] or o["primitive"], o["affordance"], o["action"],
             _vector_text(o["parameters"]["direction"]), f"{o['parameters']['force_limit_n']:.1f}",
             o["effect"]["kind"]] for o in oacs]
    print_rows(["primitive", "affordance", "action", "direction", "force_limit_n", "effect"], rows, "table")
    info(f"{len(oacs)} OACs; their IRIs with --format json")
    return 0


def _oac_show(args: argparse.Namespace) -> int:
    from wba_rules.cli.kb import _open_store
    from wba_rules.errors import KnowledgeBaseError
    from wba_rules.validation.oacs import list_oacs, oac_iri

    with _open_store(args) as kb:
        found = list_oacs(kb, args.oac) or (list_oacs(kb, oac_iri(args.oac)) if not args.oac.endswith("/oac")
                                            else [])
    if not found:
        raise KnowledgeBaseError(f"no OAC {args.oac} (an OAC exists once its hypothesis is validated)",
                                 source=args.kb)
    oac = found[0]
    if args.result_format == "json":
        print(json.dumps(oac, indent=1))
        return 0
    print(f"{oac['oac']}\n  {oac['action']} {oac['primitive_id'] or oac['primitive']} ({oac['affordance']})")
    for key, value in sorted(oac["parameters"].items()):
        shown = ", ".join(_vector_text(v) for v in value) if key.endswith("_points") else \
            _vector_text(value) if isinstance(value, list) else value
        print(f"  {key}: {shown}")
    for condition in oac["preconditions"]:
        print(f"  precondition: {condition['kind']} {condition.get('hypothesis', '')} "
              f"(belief {condition.get('belief', float('nan')):.3f})")
    print(f"  effect: {json.dumps(oac['effect'], sort_keys=True)}")
    return 0


def _oac_export(args: argparse.Namespace) -> int:
    from wba_rules.cli.kb import _open_store
    from wba_rules.files import STDOUT, check_writable
    from wba_rules.validation.oacs import oacs_document, write_oacs

    if args.output != STDOUT:
        check_writable(args.output)
    with _open_store(args) as kb:
        document = oacs_document(kb)
    write_oacs(document, args.output)
    if args.output != STDOUT:
        info(f"wrote {len(document['oacs'])} OACs to {args.output}")
    return 0
