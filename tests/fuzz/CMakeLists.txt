# Fuzz harnesses and their sanitized replay tests.
