"""The GPU engine (``run.engine = "gpu"``): the CPU engine's step on one NVIDIA GPU through numba.cuda.

:mod:`.kernels` holds the device kernels, :mod:`.engine` the host side that moves a ``Simulation``'s arrays to
the device and back, :mod:`.ensemble` many Simulations in the same launches, :mod:`.rebuild` the neighbour list
rebuilt on the device.  Nothing here is imported unless a run asks for the GPU, so numba.cuda is never a
requirement to install, run or test chuteflow.
"""
