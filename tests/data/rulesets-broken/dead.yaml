# A dead rule: grasp_cylinder's radius must be at least lambda_6 and, in a second condition, at most lambda_5.
format: wba-rules/ruleset
format_version: 1
extends: ../../../rulesets/base.yaml
name: dead
version: 1.0.0
robot: a test of wba rules check
rules:
  grasp_cylinder:
    conditions:
      - {measure: radius, min: lambda_6, margin: 0.2 * lambda_6}
      - {measure: radius, max: lambda_5, margin: 0.2 * lambda_5}
      - {measure: length, max: lambda_7, margin: 0.2 * lambda_7}
