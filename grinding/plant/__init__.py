"""What the controller does not know: the arm, the tool, the wall, contact and the sensors."""
