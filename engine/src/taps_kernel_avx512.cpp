// The node-major engine kernel built for the avx512 instruction set (see taps_kernel.inc).
#define ANC_TAPS_KERNEL_NAME taps_block_avx512
#include "taps_kernel.inc"
