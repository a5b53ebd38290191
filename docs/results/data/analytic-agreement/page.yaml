title: "The analytic backend beside MuJoCo"
about: >-
  Both backends from the same start under the same normalised actions for 1 s: the
  analytic backend beside `ideal_thrust` (point masses, the thrust vector at once) and,
  with `attitude_lag=True`, beside `rigid_body`; under smooth actions, random actions
  (slack and taut cables), quadrotor 0's thrust cut for 50 ms, and the whole team
  dropping its load for 0.1 s and catching it. Where the rotors clip in every period and
  cables snap taut and slack in turn, MuJoCo's soft cable and the analytic exact one
  part; the tension column is the largest single spike, where a catch falls one physics
  step apart.
