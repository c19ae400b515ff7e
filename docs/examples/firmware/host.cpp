// SPDX-License-Identifier: Apache-2.0
// The host side of the firmware example: output to stdout.
#include <cstdio>

void platform_write(const char* s) { std::fputs(s, stdout); }
int firmware_main();  // main.cpp

int main() { return firmware_main(); }
