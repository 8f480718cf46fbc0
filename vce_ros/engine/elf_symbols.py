"""The symbols an ELF object file defines, read from its symbol table.

numba caches a kernel as machine code (an ELF relocatable object on Linux) and as bitcode for
linking it into later compiles. To learn which symbols the kernel defines it parses the whole
bitcode at every load; this module reads the same names from the object code's symbol table
(``jit.load_cached_without_bitcode``), a few hundred microseconds instead of milliseconds.

Only 64-bit little-endian ELF (x86-64 and aarch64 Linux) is read; anything else gives None.
"""
from __future__ import annotations

import struct

ELF_MAGIC = b"\x7fELF"
ELF_CLASS_64, ELF_DATA_LSB = 2, 1  # e_ident[4], e_ident[5]
SECTION_HEADERS = struct.Struct("<Q")  # e_shoff, at 0x28
SECTION_COUNTS = struct.Struct("<HH")  # e_shentsize, e_shnum, at 0x3A
# sh_name, sh_type, sh_flags, sh_addr, sh_offset, sh_size, sh_link, sh_info, sh_addralign,
# sh_entsize
SECTION = struct.Struct("<IIQQQQIIQQ")
SYMBOL = struct.Struct("<IBBH")  # st_name, st_info, st_other, st_shndx (of 24 bytes)
SYMBOL_SIZE = 24
SHT_SYMTAB = 2
SHN_UNDEF = 0
STT_SECTION, STT_FILE = 3, 4  # symbol types that name no function or variable


def defined_symbols(obj: bytes) -> set[str] | None:
    """Names of the functions and variables ``obj`` defines (any binding); None if not ELF64 LE.

    A defined symbol has a section (not ``SHN_UNDEF``) and a name; section and file symbols
    are left out. These are the non-declaration functions and globals of the LLVM module the
    object was compiled from.
    """
    if obj[:4] != ELF_MAGIC or obj[4] != ELF_CLASS_64 or obj[5] != ELF_DATA_LSB:
        return None
    (table_at,) = SECTION_HEADERS.unpack_from(obj, 0x28)
    entry_size, count = SECTION_COUNTS.unpack_from(obj, 0x3A)
    sections = [SECTION.unpack_from(obj, table_at + k * entry_size) for k in range(count)]
    names = set()
    for _, kind, _, _, offset, size, link, _, _, _ in sections:
        if kind != SHT_SYMTAB:
            continue
        strings_at = sections[link][4]
        for at in range(offset, offset + size - SYMBOL_SIZE + 1, SYMBOL_SIZE):
            name, info, _, section = SYMBOL.unpack_from(obj, at)
            if section == SHN_UNDEF or name == 0 or info & 0xF in (STT_SECTION, STT_FILE):
                continue
            start = strings_at + name
            names.add(obj[start:obj.index(b"\0", start)].decode())
    return names


__all__ = ["defined_symbols"]
