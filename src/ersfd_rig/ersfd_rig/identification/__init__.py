"""A digital twin from run-up recordings: the rig's parameters fitted to the measured 1X response.

ROS-free (physics, analysis, campaign and the recording core only): ``measured_response`` (a
recording's complex 1X per channel and speed, its ramp, its station map), ``parameter_space``
(the fitted keys and their coordinates), ``model_response`` (the model's 1X at the measured
stations and speeds), ``problem`` (the weighted residual and its Jacobians), ``fit`` (bounded
least squares, multi-start on Dask, confidence intervals), ``identifiability`` (from the
Jacobian's singular values), ``twin`` (the twin's rig file).
"""
