# expect: the file is empty: a scenario needs at least `model` and `duration`
# whole-file
