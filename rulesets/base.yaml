# yaml-language-server: $schema=../wba_rules/rules/ruleset.schema.json
# Table I of the seed paper as a ruleset, scaled to an adult-human-sized body: its ten rules
# in the paper's forms, with its seventeen constants lambda_1 to lambda_17 and its validation
# column. The paper gives no values for the constants: each value here is ours, chosen from
# the body dimension named in its reason. Rulesets for a robot extend this file (usually
# through refinements.yaml, our own extra conditions) and replace body:.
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
    reason: "support (a >= lambda_1): the smallest plane that carries the robot is one footprint"
  lambda_2:
    value: 2 * hand_length * hand_span
    unit: m^2
    reason: "lean (a >= lambda_2): the smallest vertical plane to lean on takes both palms"
  lambda_3:
    value: 0.25 * hand_length * hand_span
    unit: m^2
    reason: "grasp plane (a in [lambda_3, lambda_4]): a quarter of a palm, or the fingers have nothing to close on"
  lambda_4:
    value: hand_length * hand_span
    unit: m^2
    reason: "grasp plane: a plane larger than one palm is carried or pushed, not grasped"
  lambda_5:
    value: 0.05 * hand_span
    unit: m
    reason: "grasp cylinder (r in [lambda_5, lambda_6]): thinner than a finger, it slips out of a closed hand"
  lambda_6:
    value: 0.25 * hand_span
    unit: m
    reason: "grasp cylinder: the largest radius a hand closes around is a diameter of half its span"
  lambda_7:
    value: 2 * hand_length
    unit: m
    reason: "grasp cylinder (||d|| <= lambda_7): shorter than two hand lengths is grasped, longer is held"
  lambda_8:
    value: 0.05 * hand_span
    unit: m
    reason: "grasp sphere (r in [lambda_8, lambda_9]): a ball smaller than a fingertip is picked, not grasped"
  lambda_9:
    value: 0.25 * hand_span
    unit: m
    reason: "grasp sphere: the largest ball a hand closes over spans half the hand"
  lambda_10:
    value: 0.05 * hand_span
    unit: m
    reason: "hold cylinder (r in [lambda_10, lambda_11]): a rail thinner than a finger cuts into the hand"
  lambda_11:
    value: 0.25 * hand_span
    unit: m
    reason: "hold cylinder: a rail the hand closes around, as for a grasp"
  lambda_12:
    value: 2 * hand_length
    unit: m
    reason: "hold cylinder (||d|| >= lambda_12): a rail longer than two hand lengths is held along it"
  lambda_13:
    value: arm_reach * shoulder_height / 2
    unit: m^2
    reason: "push plane (a <= lambda_13): a pushable face covers at most half the area the arms reach"
  lambda_14:
    value: 0.5 * arm_reach * arm_reach
    unit: m^2
    reason: "lift plane (a <= lambda_14): a board carried between both hands spans at most an arm's reach"
  lambda_15:
    value: 0.5 * arm_reach
    unit: m
    reason: "lift cylinder (r <= lambda_15): both arms close around at most an arm's reach in diameter"
  lambda_16:
    value: arm_reach
    unit: m
    reason: "lift cylinder (||d|| <= lambda_16): a liftable pipe spans at most an arm's reach"
  lambda_17:
    value: 0.5 * arm_reach
    unit: m
    reason: "lift sphere (r <= lambda_17): as for a cylinder, both arms around it"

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
    description: a small plane, of a size a hand takes hold of
    affordance: Grasp
    shape: plane
    confidence: 0.6
    conditions:
      - {measure: area, min: lambda_3, max: lambda_4, margin: 0.5 * lambda_3}
    validation: {strategy: "3", force_threshold: 0.1 * theta_4}  # ours: the Grasp row's strategy is lost

  grasp_cylinder:
    description: a thin short cylinder
    affordance: Grasp
    shape: cylinder
    confidence: 0.8
    conditions:
      - {measure: radius, min: lambda_5, max: lambda_6, margin: 0.2 * lambda_6}
      - {measure: length, max: lambda_7, margin: 0.2 * lambda_7}
    validation: {strategy: "3", force_threshold: 0.1 * theta_4}

  grasp_sphere:
    description: a small sphere
    affordance: Grasp
    shape: sphere
    confidence: 0.7
    conditions:
      - {measure: radius, min: lambda_8, max: lambda_9, margin: 0.2 * lambda_9}
    validation: {strategy: "3", force_threshold: 0.1 * theta_4}

  hold_cylinder:
    description: a thin long cylinder, such as a handrail
    affordance: Hold
    shape: cylinder
    confidence: 0.8
    conditions:
      - {measure: radius, min: lambda_10, max: lambda_11, margin: 0.2 * lambda_11}
      - {measure: length, min: lambda_12, margin: 0.2 * lambda_12}
    validation: {strategy: 2a, force_threshold: theta_3}

  push_plane:
    description: a small vertical plane of an object that can be pushed away
    affordance: Push
    shape: plane
    confidence: 0.6
    conditions:
      - {direction: normal, perpendicular_to: up, tolerance_deg: 20, margin_deg: 10}
      - {measure: area, max: lambda_13, margin: 0.5 * lambda_13}
    validation: {strategy: 1b, force_threshold: theta_2}

  lift_plane:
    description: a plane small enough to be carried
    affordance: Lift
    shape: plane
    confidence: 0.5
    conditions:
      - {measure: area, max: lambda_14, margin: 0.5 * lambda_14}
    validation: {strategy: 2b, force_threshold: theta_4}

  lift_cylinder:
    description: a cylinder small enough to be carried
    affordance: Lift
    shape: cylinder
    confidence: 0.5
    conditions:
      - {measure: radius, max: lambda_15, margin: 0.2 * lambda_15}
      - {measure: length, max: lambda_16, margin: 0.2 * lambda_16}
    validation: {strategy: 2b, force_threshold: theta_4}

  lift_sphere:
    description: a sphere small enough to be carried
    affordance: Lift
    shape: sphere
    confidence: 0.5
    conditions:
      - {measure: radius, max: lambda_17, margin: 0.2 * lambda_17}
    validation: {strategy: 2b, force_threshold: theta_4}
