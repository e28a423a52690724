/* Test-only stand-in for Windows' bcryptprimitives.dll, which wine 8.0 lacks. Rust's std
 * imports ProcessPrng from it (Windows 10 and later ship it); this shim answers with
 * advapi32's RtlGenRandom (SystemFunction036), which wine has. Never shipped in the FMU.
 *   x86_64-w64-mingw32-gcc -shared -O2 -o bcryptprimitives.dll processprng.c -ladvapi32 */
#include <windows.h>

BOOLEAN WINAPI SystemFunction036(PVOID buffer, ULONG length);

__declspec(dllexport) BOOL WINAPI ProcessPrng(PBYTE data, SIZE_T length) {
    while (length > 0) {
        ULONG chunk = length > 0x40000000 ? 0x40000000 : (ULONG)length;
        if (!SystemFunction036(data, chunk)) return FALSE;
        data += chunk;
        length -= chunk;
    }
    return TRUE;
}
