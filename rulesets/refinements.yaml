# yaml-language-server: $schema=../wba_rules/rules/ruleset.schema.json
# Our own refinements of Table I, kept apart from the paper's rules in base.yaml: extra
# conditions on the oriented bounding box of a plane's inliers. A plane is grasped across its
# middle extent, which must fit in the hand; a plane is carried only if its longest side fits
# between both hands. The paper's area conditions stay. The robot rulesets extend this file.
format: wba-rules/ruleset
format_version: 1
extends: base.yaml
name: refinements
version: 1.1.0
robot: adult-human-sized humanoid (reference body)
description: >
  Table I of the seed paper (base.yaml) with extent conditions on grasped and lifted planes.

constants:
  grasp_width:
    value: hand_span
    unit: m
    reason: "ours: a plane is grasped across its middle extent, which must fit within the hand span"
  carry_span:
    value: arm_reach
    unit: m
    reason: "ours: a carried plane's longest side spans at most the reach of one arm, between both hands"

rules:
  grasp_plane:
    conditions:
      - {measure: area, min: lambda_3, max: lambda_4, margin: 0.5 * lambda_3}
      - {measure: extent_middle, max: grasp_width, margin: 0.2 * grasp_width}
  lift_plane:
    conditions:
      - {measure: area, max: lambda_14, margin: 0.5 * lambda_14}
      - {measure: extent_major, max: carry_span, margin: 0.2 * carry_span}
