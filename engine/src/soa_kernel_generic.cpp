// The SoA engine kernel built for the generic instruction set (see soa_kernel.inc).
#define ANC_SOA_KERNEL_NAME soa_block_generic
#include "soa_kernel.inc"
