title: "The FPR's wrench observer and impedance"
about: >-
  The impedance controller flown through the benchmark runner's path: the force estimate
  of the constant [3, −2, 0] N, [0, 0, 0.3] N m wrench of `fpr/external-wrench` after its
  onset for each observer gain K_O (on the model its time constant is 1/K_O, eq. 12; the
  paper's target for the steady error is within 5 %), the platform's apparent stiffness
  against K^d, and the contact force of `fpr/contact` against the desired push. With
  rotors and the attitude loop the thrust lags the command while the robot answers the
  onset, and the observer, which uses the commanded τ = Jᵀf, briefly counts that lag as
  external wrench.
