# expect: the file is empty
# whole-file
~
