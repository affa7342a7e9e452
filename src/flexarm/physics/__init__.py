"""WHAT THE EQUATIONS SAY: pure functions of (model terms ``P``, state, workspace ``W``).

``eom`` is THE kernel (Mt and the bias, eqs 40-46 with the consistent terms, gravity and
damping); ``solve`` partitions the joints, solves the accelerations and the drive loads and
iterates the quasi-static modes; ``energy`` evaluates the energies on output rows;
``jacobian`` differentiates the kernel (its complex-step derivative mode); ``state`` is the
state and workspace layout. Everything here is numba-compiled (imported lazily by the floors
above, so ``import flexarm`` does not pay for numba).
"""
