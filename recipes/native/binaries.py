"""What a built kernel library holds, read from its file: ELF (Linux), PE (Windows), Mach-O
(macOS), 64-bit little-endian only, with nothing beyond Python.

A cross-built library cannot be loaded here, so `targets.cross_build` checks it this way
instead: the right format and machine, every kernel exported, and nothing needed at run time
that its platform may lack (a glibc newer than the floor, a MinGW runtime DLL, a dylib other
than libSystem). Formats: the ELF-64 object file format (System V ABI, with the GNU symbol
versioning sections), Microsoft's PE/COFF specification, Apple's <mach-o/loader.h> and
<mach-o/nlist.h>.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass, field
from pathlib import Path


class FormatError(Exception):
    """Not a 64-bit little-endian library of a known format, or a truncated one."""


@dataclass(frozen=True)
class Library:
    """A library file's format, machine, exported names and run-time needs.

    needs: shared libraries it names (ELF DT_NEEDED is not read: the versions say more),
    PE imported DLLs, Mach-O LC_LOAD_DYLIB paths. versions: ELF symbol versions it requires
    (e.g. GLIBC_2.14). min_os: a Mach-O's LC_BUILD_VERSION minimum, as (major, minor).
    signed: a Mach-O carries a code signature (LC_CODE_SIGNATURE; macOS on arm64 loads no
    unsigned code, an ad-hoc signature is enough)."""

    format: str  # "elf", "pe", "macho"
    machine: str  # "x86_64", "arm64"
    exports: frozenset[str]
    needs: frozenset[str] = field(default_factory=frozenset)
    versions: frozenset[str] = field(default_factory=frozenset)
    min_os: tuple[int, int] | None = None
    signed: bool = False


def _cstr(data: bytes, at: int) -> str:
    end = data.index(b"\0", at)
    return data[at:end].decode("ascii", "replace")


def _elf(data: bytes) -> Library:
    if data[4] != 2 or data[5] != 1:
        raise FormatError("not a 64-bit little-endian ELF file")
    machine = {0x3E: "x86_64", 0xB7: "arm64"}.get(struct.unpack_from("<H", data, 0x12)[0], "?")
    (shoff,) = struct.unpack_from("<Q", data, 0x28)
    shentsize, shnum = struct.unpack_from("<HH", data, 0x3A)
    sections = [
        struct.unpack_from("<IIQQQQIIQQ", data, shoff + i * shentsize) for i in range(shnum)
    ]
    exports: set[str] = set()
    versions: set[str] = set()
    for _, kind, _, _, offset, size, link, info, _, entsize in sections:
        strtab = sections[link][4]
        if kind == 11:  # SHT_DYNSYM: defined global or weak symbols are the exports
            for at in range(offset + entsize, offset + size, entsize):  # entry 0 is null
                name, st_info, _, shndx = struct.unpack_from("<IBBH", data, at)
                if shndx != 0 and st_info >> 4 in (1, 2):
                    exports.add(_cstr(data, strtab + name))
        elif kind == 0x6FFFFFFE:  # SHT_GNU_verneed: info entries, each with its aux chain
            at = offset
            for _ in range(info):
                _, count, _, aux, nxt = struct.unpack_from("<HHIII", data, at)
                a = at + aux
                for _ in range(count):
                    _, _, _, name, anext = struct.unpack_from("<IHHII", data, a)
                    versions.add(_cstr(data, strtab + name))
                    a += anext
                at += nxt
    return Library("elf", machine, frozenset(exports), versions=frozenset(versions))


def _pe(data: bytes) -> Library:
    coff = struct.unpack_from("<I", data, 0x3C)[0]
    if data[coff : coff + 4] != b"PE\0\0":
        raise FormatError("no PE signature")
    mach, nsections = struct.unpack_from("<HH", data, coff + 4)
    opt_size = struct.unpack_from("<H", data, coff + 20)[0]
    opt = coff + 24
    if struct.unpack_from("<H", data, opt)[0] != 0x20B:
        raise FormatError("not a PE32+ (64-bit) image")
    sections = [
        struct.unpack_from("<IIII", data, opt + opt_size + i * 40 + 8) for i in range(nsections)
    ]

    def offset(rva: int) -> int:  # a virtual address -> its place in the file
        for vsize, vaddr, raw_size, raw in sections:
            if vaddr <= rva < vaddr + max(vsize, raw_size):
                return raw + rva - vaddr
        raise FormatError(f"address {rva:#x} lies in no section")

    export_rva, import_rva = (struct.unpack_from("<I", data, opt + 112 + i * 8)[0] for i in (0, 1))
    exports: set[str] = set()
    if export_rva:
        count, names = struct.unpack_from("<I4xI", data, offset(export_rva) + 24)
        for i in range(count):
            exports.add(
                _cstr(data, offset(struct.unpack_from("<I", data, offset(names) + 4 * i)[0]))
            )
    needs: set[str] = set()
    at = offset(import_rva) if import_rva else -1
    while at >= 0 and (name := struct.unpack_from("<I", data, at + 12)[0]):
        needs.add(_cstr(data, offset(name)))
        at += 20
    machine = {0x8664: "x86_64", 0xAA64: "arm64"}.get(mach, "?")
    return Library("pe", machine, frozenset(exports), needs=frozenset(needs))


def _macho(data: bytes) -> Library:
    cpu, _, filetype, ncmds = struct.unpack_from("<iiII", data, 4)
    machine = {0x01000007: "x86_64", 0x0100000C: "arm64"}.get(cpu, "?")
    exports: set[str] = set()
    needs: set[str] = set()
    min_os = None
    signed = False
    at = 32
    for _ in range(ncmds):
        cmd, size = struct.unpack_from("<II", data, at)
        if cmd == 0x2:  # LC_SYMTAB: external symbols defined in a section are the exports
            symoff, nsyms, stroff, _ = struct.unpack_from("<IIII", data, at + 8)
            for i in range(nsyms):
                strx, ntype = struct.unpack_from("<IB", data, symoff + 16 * i)
                if ntype & 0xE0 == 0 and ntype & 0x01 and ntype & 0x0E == 0x0E:
                    exports.add(_cstr(data, stroff + strx).removeprefix("_"))
        elif cmd == 0xC:  # LC_LOAD_DYLIB
            needs.add(_cstr(data, at + struct.unpack_from("<I", data, at + 8)[0]))
        elif cmd == 0x32:  # LC_BUILD_VERSION: minos is xxxx.yy.zz in nibbles
            minos = struct.unpack_from("<I", data, at + 12)[0]
            min_os = (minos >> 16, (minos >> 8) & 0xFF)
        elif cmd == 0x1D:  # LC_CODE_SIGNATURE
            signed = True
        at += size
    if filetype != 6:  # MH_DYLIB
        raise FormatError(f"a Mach-O file of type {filetype}, not a dynamic library")
    return Library(
        "macho", machine, frozenset(exports), needs=frozenset(needs), min_os=min_os, signed=signed
    )


def read(path: Path) -> Library:
    """The library at path, by its first bytes; FormatError for anything else."""
    data = path.read_bytes()
    try:
        if data[:4] == b"\x7fELF":
            return _elf(data)
        if data[:2] == b"MZ":
            return _pe(data)
        if data[:4] == b"\xcf\xfa\xed\xfe":
            return _macho(data)
    except (struct.error, IndexError, ValueError) as e:
        raise FormatError(f"{path.name}: truncated or malformed ({e})") from None
    raise FormatError(f"{path.name}: not an ELF, PE or 64-bit Mach-O file")


def glibc_floor(versions: frozenset[str]) -> tuple[int, ...]:
    """The newest GLIBC_x.y among an ELF library's required versions: the oldest glibc it
    loads on; () when it requires none."""
    found = [
        tuple(int(p) for p in v.removeprefix("GLIBC_").split("."))
        for v in versions
        if v.startswith("GLIBC_") and v.removeprefix("GLIBC_").replace(".", "").isdigit()
    ]
    return max(found, default=())
