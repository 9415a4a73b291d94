"""Code labs: the learner writes a function, the checks say what is wrong, and a passing function
can train the cart-pole in place of the library's.

    catalog   the labs as data (chapters/labs/NAME/): title, chapter, functions, hints, mistakes
    files     the learner's files in the user data directory, written atomically, reset with a backup
    checks/   the cases of each lab, their expected values from calculators/, and typical mistakes
    sandbox   the separate process that runs the learner's code under a time limit
    runner    runs a lab's checks in the sandbox and judges the results (a Report)
    training  puts a learner's function in place of the library's for a training run

Everything here but ``training`` and ``sandbox`` is standard library only, so ``tutor lab list``,
``check`` and ``hint`` start without numpy, jax or textual.
"""
