# yaml-language-server: $schema=../wba_rules/rules/ruleset.schema.json
# Table I of the seed paper as a ruleset, scaled to an adult-human-sized body.
# The seed gives the form of every rule but no values for its constants: each value here is
# ours, chosen from the body dimension named in its reason. Rulesets for a robot extend this
# file and replace body: (and, where the robot differs in kind, constants or rules).
format: wba-rules/ruleset
format_version: 1
name: base
version: 1.1.0
robot: adult-human-sized humanoid (reference body)
description: >
  Whole-body affordances of planes, cylinders and spheres (Table I of the seed paper):
  support and lean on large planes, grasp small planes, thin short cylinders and small
  spheres, hold thin long cylinders, push small vertical planes, lift small primitives.

body:
  hand_span: 0.20          # m
  hand_length: 0.19        # m
  arm_reach: 0.70          # m
  shoulder_height: 1.45    # m
  foot_length: 0.26        # m
  foot_width: 0.10         # m
  max_step_height: 0.25    # m
  body_mass: 70.0          # kg
  max_push_force: 150.0    # N
  max_lift_mass: 10.0      # kg

constants:
  lambda_1:
    value: foot_length * foot_width
    unit: m^2
    reason: smallest plane that supports the robot is one footprint (foot_length x foot_width)
  lambda_2:
    value: 2 * hand_length * hand_span
    unit: m^2
    reason: smallest vertical plane to lean on takes both palms (hand_length x hand_span each)
  lambda_3:
    value: 0.25 * hand_span
    unit: m
    reason: largest radius a hand closes around is a diameter of half the hand span
  lambda_4:
    value: 2 * hand_length
    unit: m
    reason: a cylinder shorter than two hand lengths is grasped, a longer one is held (a handrail)
  lambda_5:
    value: hand_span
    unit: m
    reason: a plane is grasped across its middle extent, which must fit within the hand span
  lambda_6:
    value: arm_reach * shoulder_height / 2
    unit: m^2
    reason: a pushable plane covers at most half the reachable frontal area (arm_reach x shoulder_height)
  lambda_7:
    value: arm_reach
    unit: m
    reason: a liftable primitive spans at most the reach of one arm (carried between both hands)

  # The validation thresholds of the seed paper's strategies (Sec. III), body-scaled like the lambdas.
  theta_1:
    value: body_mass * gravity
    unit: N
    reason: "strategy 1a (touch, it must resist): a support carries the robot's whole weight"
  theta_2:
    value: max_push_force
    unit: N
    reason: "strategy 1b (touch, it must give way): a pushable object moves before the robot's largest push"
  theta_3:
    value: 0.5 * body_mass * gravity
    unit: N
    reason: "strategy 2a (grasp, it must resist): a handrail takes half the weight of a robot steadying itself"
  theta_4:
    value: max_lift_mass * gravity
    unit: N
    reason: "strategy 2b (grasp, it must give way): a liftable object weighs less than the arms lift"

fit_quality:
  rms_limit: 0.02          # m: a fit with this rms or worse has quality 0

rules:
  support_plane:
    description: a large upward-facing plane carries the robot's weight
    affordance: Support
    shape: plane
    confidence: 0.9
    conditions:
      - {direction: normal, parallel_to: up, tolerance_deg: 15, margin_deg: 10}
      - {measure: area, min: lambda_1, margin: 0.5 * lambda_1}
    validation: {strategy: 1a, force_threshold: theta_1}

  lean_plane:
    description: a large vertical plane to lean on
    affordance: Lean
    shape: plane
    confidence: 0.8
    conditions:
      - {direction: normal, perpendicular_to: up, tolerance_deg: 15, margin_deg: 10}
      - {measure: area, min: lambda_2, margin: 0.5 * lambda_2}
    validation: {strategy: 1a, force_threshold: 0.3 * theta_1}  # ours: leaning loads a wall with a third of the weight

  grasp_plane:
    description: a small plane, narrow enough to be grasped across
    affordance: Grasp
    shape: plane
    confidence: 0.6
    conditions:
      - {measure: extent_middle, max: lambda_5, margin: 0.2 * lambda_5}
      - {measure: area, max: lambda_2, margin: 0.5 * lambda_2}
    validation: {strategy: "3", force_threshold: 0.1 * theta_4}  # ours: see the README, Validation

  grasp_cylinder:
    description: a thin short cylinder
    affordance: Grasp
    shape: cylinder
    confidence: 0.8
    conditions:
      - {measure: radius, max: lambda_3, margin: 0.2 * lambda_3}
      - {measure: length, max: lambda_4, margin: 0.2 * lambda_4}
    validation: {strategy: "3", force_threshold: 0.1 * theta_4}

  grasp_sphere:
    description: a small sphere
    affordance: Grasp
    shape: sphere
    confidence: 0.7
    conditions:
      - {measure: radius, max: lambda_3, margin: 0.2 * lambda_3}
    validation: {strategy: "3", force_threshold: 0.1 * theta_4}

  hold_cylinder:
    description: a thin long cylinder, such as a handrail
    affordance: Hold
    shape: cylinder
    confidence: 0.8
    conditions:
      - {measure: radius, max: lambda_3, margin: 0.2 * lambda_3}
      - {measure: length, min: lambda_4, margin: 0.2 * lambda_4}
    validation: {strategy: 2a, force_threshold: theta_3}

  push_plane:
    description: a small vertical plane of an object that can be pushed away
    affordance: Push
    shape: plane
    confidence: 0.6
    conditions:
      - {direction: normal, perpendicular_to: up, tolerance_deg: 20, margin_deg: 10}
      - {measure: area, max: lambda_6, margin: 0.5 * lambda_6}
    validation: {strategy: 1b, force_threshold: theta_2}

  lift_plane:
    affordance: Lift
    shape: plane
    confidence: 0.5
    conditions:
      - {measure: extent_major, max: lambda_7, margin: 0.2 * lambda_7}
    validation: {strategy: 2b, force_threshold: theta_4}

  lift_cylinder:
    affordance: Lift
    shape: cylinder
    confidence: 0.5
    conditions:
      - {measure: length, max: lambda_7, margin: 0.2 * lambda_7}
      - {measure: radius, max: 0.5 * lambda_7, margin: 0.1 * lambda_7}
    validation: {strategy: 2b, force_threshold: theta_4}

  lift_sphere:
    affordance: Lift
    shape: sphere
    confidence: 0.5
    conditions:
      - {measure: radius, max: 0.5 * lambda_7, margin: 0.1 * lambda_7}
    validation: {strategy: 2b, force_threshold: theta_4}
