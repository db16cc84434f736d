"""User solvers: a user's own FK or IK function, run where it cannot take kinsim down.

Modules:

- ``user``: a serial robot whose paths a user's IK function solves
- ``sandbox``: a user's function called in a child process, with time and memory limits
- ``sandbox_worker``: that child process: imports the function and answers over a pipe
- ``process_tree``: process trees that end with their time limit and with their parent
"""
