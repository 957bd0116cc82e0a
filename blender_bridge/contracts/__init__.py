"""Contracts: each operation's arguments and result, declared once for server and bridge.

One module per tool group, holding pydantic models only (no bpy, no I/O), so both sides
import them: the MCP server derives its tool schemas from them and validates calls at the
edge; the bridge's dispatch validates every request with the same model before the operation
runs (`@operation(name, args=Model)`), whoever the client is.
"""
