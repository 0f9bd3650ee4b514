"""The built-in robots' registrations (sim/robot.py loads them by name)."""
