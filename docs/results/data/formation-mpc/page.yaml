title: "The formation MPC's solve time"
about: >-
  One QP's wall time (the linearised problem's assembly, OSQP's set-up or update, and
  solve) and its thread's CPU time, for one agent's QP (decentralized) and the
  centralized QP (sparse and condensed), each in its fixed pattern (`qp_pattern: fixed`,
  the default: OSQP set up once, then updated and warm-started) and set up anew
  (`dynamic`), 20 Hz control, horizon 10, on one core (`OMP_NUM_THREADS=1`) of the shared
  development machine, whose load changes the absolute times.
