"""The bridge: runs inside Blender, serves the dispatch table over a local socket.

Hosts: headless (`python -m blender_bridge`, bpy wheel) and, later, the Blender GUI as an
extension. Importing this package does not import bpy, so the server can share
`blender_bridge.protocol` without Blender.
"""
