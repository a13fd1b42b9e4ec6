"""LeRobot policy types of this plugin, one folder each (`configuration_<type>.py`, `modeling_<type>.py`,
`processor_<type>.py`), as LeRobot's own `lerobot/policies/<type>/` folders.

Importing a `configuration_*` module registers its `--policy.type`; LeRobot finds the modeling and processor
modules by replacing `configuration_` in the module name, so they load only when a policy is built.
"""
