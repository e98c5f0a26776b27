"""Lab grading: run untrusted student code in a separate process and check what it returns."""
