// The node-major engine kernel built for the generic instruction set (see taps_kernel.inc).
#define ANC_TAPS_KERNEL_NAME taps_block_generic
#define ANC_TAPS_VECTOR_BYTES 16
#include "taps_kernel.inc"
