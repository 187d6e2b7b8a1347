# optimize: filled in by its issue
