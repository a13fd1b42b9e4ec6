"""LeRobot robot plugins of lerobot-scout (the layout mirrors LeRobot's `lerobot/robots/`).

`scout_franka`: a Franka Panda behind the SCOUT interaction contract, one `send_action` per whole attempt, with
replay backends (recorded real or simulated attempts), a MuJoCo backend for making recordings, and a hardware
backend (optional extra `franka`). Importing `lerobot_scout` registers `--robot.type=scout_franka` and
`--env.type=scout_franka` when LeRobot is installed.
"""
