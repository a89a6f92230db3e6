# A boundary off by a unit slip: a handrail at least 40 cm long, written in centimetres where metres are meant.
format: wba-rules/ruleset
format_version: 1
extends: ../../../rulesets/base.yaml
name: unit-slip
version: 1.0.0
robot: a test of wba rules check
rules:
  hold_cylinder:
    conditions:
      - {measure: radius, min: lambda_10, max: lambda_11, margin: 0.2 * lambda_11}
      - {measure: length, min: 40, margin: 8}
