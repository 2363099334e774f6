# expect: the file is empty
# whole-file
# FIXME: the message speaks of a model (`a model needs at least `bodies` and `joints``), not a scenario
