title: "Speed: where an ACTS env step goes"
about: >-
  `benchmarks/profile_step.py`: ACTS-v1 at `thrust_vector`, `rigid_body`, hover, 100 Hz
  (6 substeps). First table: each stage called in chunks on the present state with no
  profiler (medians over the repeats): the wrapped and unwrapped step, the physics alone,
  raw `mj_step` on a copy of the model and state, the step kernel's one compiled call and
  its parts (indented), and what a controller or a user reads on top; the last row is
  the Python around the kernel, by difference. Second table: the same step under
  cProfile, the functions with the largest own time (cProfile inflates small Python
  functions: read its shares, and the first table for the absolute costs). Run on one
  thread of the shared 2-core development machine (`nice -n 10`).
