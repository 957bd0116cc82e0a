"""The MCP server (stdio): pydantic-typed tools that drive a Blender bridge. Never imports bpy."""
