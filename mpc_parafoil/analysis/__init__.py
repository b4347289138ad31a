"""The analysis layer: what a model can fly, computed from its dynamics.

Operating points (:mod:`.trim_point`, :mod:`.trim`), Jacobians and discretization
(:mod:`.linearize`), modes (:mod:`.modes`), glide polars and turns (:mod:`.polar`), the RK4
stability step (:mod:`.stiffness`), all of it once per model (:mod:`.performance`), and the seed's
own linear formulation (:mod:`.seed_elements`, :mod:`.seed_trace`, :mod:`.seed_linear`). It imports
only the model layer and the helpers below it.
"""
