# yaml-language-server: $schema=../../wba_rules/rules/ruleset.schema.json
# A ruleset for a new robot: a quadruped with a manipulator arm on its back (Spot-sized with its
# arm; approximate figures, not a datasheet: replace them with your robot's). It shows what an
# author changes: the body, a constant that means something else for four legs (lambda_1, the
# smallest plane that supports the robot, is its stance, not one foot), and a new affordance type
# with its own rule (Step, a Support one paw can stand on while climbing).
# Check it: wba rules check examples/quadruped/quadruped-arm.yaml --scenarios examples/quadruped/scenarios.yaml
format: wba-rules/ruleset
format_version: 1
extends: ../../rulesets/refinements.yaml
name: quadruped-arm
version: 1.0.0
robot: quadruped with a manipulator arm (about 0.7 m high at the arm's base, 40 kg with the arm)
description: >
  Table I with our refinements for a quadruped: supports must take the whole stance, the gripper's
  opening scales the grasps, and level surfaces within a step's height are Step affordances.

body:
  hand_span: 0.09          # the gripper's widest opening
  hand_length: 0.12        # the gripper's fingers
  arm_reach: 0.90
  shoulder_height: 0.70    # the arm's base on the body, standing
  foot_length: 0.05        # one paw
  foot_width: 0.05
  max_step_height: 0.30    # it climbs stairs
  body_mass: 40.0
  max_push_force: 80.0
  max_lift_mass: 11.0

constants:
  lambda_1:
    value: 0.90 * 0.45
    unit: m^2
    reason: "support (a >= lambda_1): a quadruped stands on all four feet, so a supporting plane spans its stance,
      0.90 m from front to hind feet by 0.45 m across"
  paw:
    value: foot_length * foot_width
    unit: m^2
    reason: "step: the contact of one paw"

affordances:
  Step:
    parent: Support
    description: a level surface one paw can stand on while climbing

rules:
  step_plane:
    description: a level surface, no higher than a step, for one paw
    affordance: Step
    shape: plane
    confidence: 0.6
    conditions:
      - {direction: normal, parallel_to: up, tolerance_deg: 10, margin_deg: 6}
      - {measure: area, min: 4 * paw, margin: 2 * paw}
      - {measure: height, max: max_step_height, margin: 0.2 * max_step_height}
    validation: {strategy: 1a, force_threshold: 0.5 * theta_1}
