# yaml-language-server: $schema=../wba_rules/rules/ruleset.schema.json
# A knee-high humanoid (about 0.6 m tall, 5 kg, NAO-sized; approximate figures). Swapping
# this for armar3.yaml on the same scene changes the affordances: small planes become
# support surfaces, and a mug is too thick to grasp.
format: wba-rules/ruleset
format_version: 1
extends: refinements.yaml
name: small-humanoid
version: 1.1.0
robot: knee-high humanoid (about 0.6 m, 5 kg)

body:
  hand_span: 0.05
  hand_length: 0.05
  arm_reach: 0.22
  shoulder_height: 0.40
  foot_length: 0.16
  foot_width: 0.09
  max_step_height: 0.04
  body_mass: 5.5
  max_push_force: 10.0
  max_lift_mass: 0.3
