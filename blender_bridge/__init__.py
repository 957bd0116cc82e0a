"""The bridge: runs inside Blender, serves the dispatch table over a local socket.

Hosts: headless (`python -m blender_bridge`, bpy wheel; headless.py) and the Blender GUI as an
extension (timer_host.py, one bpy.app.timers poll; its interface in ui/). Importing this package does not import bpy, so the server can share
`blender_bridge.protocol` without Blender.
"""
