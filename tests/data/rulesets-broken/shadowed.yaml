# A shadowed rule: support_floor fires only on level planes larger than two footprints, where support_plane
# (within 15 degrees of level, larger than one footprint, prior 0.9) fires too.
format: wba-rules/ruleset
format_version: 1
extends: ../../../rulesets/base.yaml
name: shadowed
version: 1.0.0
robot: a test of wba rules check
rules:
  support_floor:
    affordance: Support
    shape: plane
    confidence: 0.5
    conditions:
      - {direction: normal, parallel_to: up, tolerance_deg: 5, margin_deg: 4}
      - {measure: area, min: 2 * lambda_1, margin: lambda_1}
    validation: {strategy: 1a, force_threshold: theta_1}
