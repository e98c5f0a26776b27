"""Quadrotor flight: mixer, attitude and position controllers, IMU model, attitude estimators.

- :mod:`~attitude_lab.flight.mixer` — allocation from the model's rotor sites and gear.
- :mod:`~attitude_lab.flight.control` — quaternion (geometric) and ZYX Euler attitude
  controllers, position controller.
- :mod:`~attitude_lab.flight.imu` — gyro/accelerometer with seeded noise and bias.
- :mod:`~attitude_lab.flight.estimation` — complementary and Mahony filters.
- :mod:`~attitude_lab.flight.scenarios` — hover, attitude-step, yaw-spin, figure-eight, flip:
  the hook used by ``attitude-lab run quadrotor --scenario NAME``.

Importing this package imports nothing heavy and no MuJoCo: everything it needs from the
model (rotor sites, actuator gear, masses, sensors) comes from
:class:`attitude_lab.sim.capture.ModelInfo`.
"""
