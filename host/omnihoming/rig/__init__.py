"""The rig around a board: the virtual board (the real firmware on the MicroPython unix port behind a
pty), the firmware image, flashing, a fault-injecting line, and opening the board a command means."""
