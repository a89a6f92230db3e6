# yaml-language-server: $schema=../wba_rules/rules/ruleset.schema.json
# ARMAR-III (KIT): a humanoid upper body on a holonomic platform. The body values are
# approximate figures for a robot of ARMAR-III's size, not measurements from its datasheet:
# replace them with your robot's. Constants and rules come from base.yaml (Table I) through
# refinements.yaml (our extra conditions).
format: wba-rules/ruleset
format_version: 1
extends: refinements.yaml
name: armar3
version: 1.1.0
robot: ARMAR-III-sized humanoid (approximate dimensions)

body:
  model: armar3_upper_body  # the URDF wba reach builds the arm's reachability map from
  hand_span: 0.20
  hand_length: 0.20
  arm_reach: 0.75
  shoulder_height: 1.30
  foot_length: 0.60        # the mobile platform stands in for feet: its footprint
  foot_width: 0.40
  max_step_height: 0.02    # a wheeled base climbs no steps
  body_mass: 135.0
  max_push_force: 100.0
  max_lift_mass: 3.0
