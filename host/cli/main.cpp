#include <cstdio>
int main() { std::puts("semfuse"); return 0; }
