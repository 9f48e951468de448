"""The aircraft side of the closed loop: our F-16 flight control law and the pilot model."""
