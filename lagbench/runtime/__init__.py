"""The process a run lives in: BLAS threads and the C allocator, set as lagbench is imported,
and the memory guard that refuses a run the machine cannot hold.

Nothing here imports NumPy at the package level: blas_threads must run before it loads.
"""
