// Implemented in a later commit.
int main() { return 1; }
