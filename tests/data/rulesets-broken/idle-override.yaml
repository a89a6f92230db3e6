# An extends override that does nothing: lambda_6 misspelt, so grasp_cylinder keeps base.yaml's lambda_6.
format: wba-rules/ruleset
format_version: 1
extends: ../../../rulesets/base.yaml
name: idle-override
version: 1.0.0
robot: a test of wba rules check
constants:
  lamda_6:
    value: 0.3 * hand_span
    unit: m
    reason: "grasp cylinder: a wider hand closes around thicker handles"
