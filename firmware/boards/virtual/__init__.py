"""The virtual board: a simulated turntable, line sensor and sonar looking into a 2-D world."""
