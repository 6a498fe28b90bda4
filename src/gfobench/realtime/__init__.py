"""The control-loop API: a controller built once per hand, stepped at every control period,
and batched solves of many grasps."""
