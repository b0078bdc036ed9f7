// Tests arrive with the implementation.
