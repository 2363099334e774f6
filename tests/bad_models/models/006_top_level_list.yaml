# expect: `the file` must be a mapping, found a list
- bodies
- joints
