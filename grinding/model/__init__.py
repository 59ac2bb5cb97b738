"""What the controller knows of the robot (its model), and the operating point derived from
it."""
