int main() { return 0; }  // Implemented in a later commit.
