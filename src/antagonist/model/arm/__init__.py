"""A planar two-joint arm (shoulder, elbow) driven by six Hill-type muscles.

The arm is the paper's joint grown by one link: each muscle is the project's Hill
muscle (:class:`~antagonist.model.parameters.MuscleParams`, any curve family), acting on
the joints through a 2 x 6 moment-arm matrix. Modules:

* :mod:`~antagonist.model.arm.parameters`: validated parameter records and the cited
  default arm (Li & Todorov 2004);
* :mod:`~antagonist.model.arm.kernels`: the compiled physics (muscle lengths, forces,
  torques, mass matrix, Coriolis and gravity terms, joint stops, forward dynamics);
* :mod:`~antagonist.model.arm.stiffness`: joint and endpoint stiffness and viscosity in
  closed form, and the stiffness ellipse;
* :mod:`~antagonist.model.arm.api`: the same physics as numpy functions over arrays of
  postures.

Conventions (docs/model.md, "The two-joint arm"): q = (q1, q2) [rad], q1 the shoulder
angle from the x axis, q2 the elbow angle relative to the upper arm (0 = arm straight),
both positive counter-clockwise (flexion); τ = R(q) F is positive in flexion.
"""
