"""MCP tools, one module per concern; every module's @tool functions are discovered."""
