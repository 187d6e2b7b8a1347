# collision: filled in by its issue
