"""ROS-free analysis of a run: the signal analysis (order tracking, orbits, spectra, Bode-curve
features, critical speeds) and the run pipeline fed with it (:mod:`.samples`: the messages as
plain data; :mod:`.session`: one run's analysis; :mod:`.offline`: the same fed from a recording;
:mod:`.theory`: the steady-state theory overlay of the probes)."""
