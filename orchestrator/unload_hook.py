"""Remove pythonfmu 0.7's use-after-free at process exit from an FMU's Linux binary.

pythonfmu keeps its interpreter owner in a namespace-scope `std::shared_ptr<PyState>
pyState` and also registers `onLibraryUnload` (-> `finalizePythonInterpreter`, which runs
`pyState = nullptr`) in the library's .fini_array. At exit() glibc first runs the static
destructors (__cxa_atexit: `pyState`'s destructor finalizes Python and frees the PyState
with its control block), then `_dl_fini` calls the .fini_array entry, which decrements the
use count inside the freed block: a write into freed heap memory, detected later as
`free(): corrupted unsorted chunks` in numpy's libgfortran's exit-time close_units (or
not, depending on the heap's layout; valgrind: "Invalid read ... in finalizePythonInterpreter
... block free'd by __run_exit_handlers"). On a real unload (dlclose) the static destructors
finalize Python too, so the .fini_array entry is redundant on Linux: it is pointed at
`fmi2GetTypesPlatform` (returns a constant, no effect). The binary is changed only when
every piece is found as expected; otherwise it is left as it is (returns False).
"""
from __future__ import annotations

import struct

UNLOAD_HOOK = b"_ZN12_GLOBAL__N_115onLibraryUnloadEv"
HARMLESS = b"fmi2GetTypesPlatform"
R_X86_64_RELATIVE = 8
SHT_SYMTAB, SHT_RELA, SHT_DYNSYM, SHT_FINI_ARRAY = 2, 4, 11, 15


def sections(image: bytes) -> list[tuple]:
    """[(type, offset, size, link, entry size, address)] of an ELF64 little-endian image."""
    if image[:4] != b"\x7fELF" or image[4] != 2 or image[5] != 1:
        return []
    header_offset, = struct.unpack_from("<Q", image, 0x28)
    entry_size, count = struct.unpack_from("<HH", image, 0x3A)
    found = []
    for k in range(count):
        (_, kind, _, address, offset, size, link, _, _, entsize) = struct.unpack_from(
            "<IIQQQQIIQQ", image, header_offset + k * entry_size)
        found.append((kind, offset, size, link, entsize, address))
    return found


def symbol_values(image: bytes, table: tuple, strings: tuple, names) -> dict:
    values = {}
    _, offset, size, _, entsize, _ = table
    for start in range(offset, offset + size, entsize):
        name, _, _, _, value, _ = struct.unpack_from("<IBBHQQ", image, start)
        end = image.index(b"\0", strings[1] + name)
        text = image[strings[1] + name:end]
        if text in names and value:
            values[text] = value
    return values


def hook_addresses(image: bytes, table) -> dict:
    """{name: address} of UNLOAD_HOOK and HARMLESS found in the image's symbol tables."""
    values = {}
    for section in table:
        if section[0] in (SHT_SYMTAB, SHT_DYNSYM):
            values.update(symbol_values(image, section, table[section[3]],
                                        (UNLOAD_HOOK, HARMLESS)))
    return values


def without_unload_hook(image: bytes) -> bytes | None:
    """The image with its .fini_array's onLibraryUnload entry made harmless, or None when
    the image is not the expected pythonfmu 0.7 linux64 binary."""
    table = sections(image)
    values = hook_addresses(image, table)
    fini = [s for s in table if s[0] == SHT_FINI_ARRAY]
    if len(values) != 2 or len(fini) != 1:
        return None
    low, high = fini[0][5], fini[0][5] + fini[0][2]
    patched, changed = bytearray(image), 0
    for kind, offset, size, _, entsize, _ in table:
        if kind != SHT_RELA:
            continue
        for start in range(offset, offset + size, entsize):
            target, info, addend = struct.unpack_from("<QQq", image, start)
            if (info & 0xFFFFFFFF == R_X86_64_RELATIVE and low <= target < high
                    and addend == values[UNLOAD_HOOK]):
                struct.pack_into("<QQq", patched, start, target, info, values[HARMLESS])
                changed += 1
    return bytes(patched) if changed == 1 else None
