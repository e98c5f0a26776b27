"""Quadrotor flight: mixer, attitude and position controllers, IMU model, attitude estimators."""
