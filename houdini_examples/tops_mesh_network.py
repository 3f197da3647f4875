"""Builds the TOPs network of tops_mesh_recipe.md: a ROP Fetch TOP cooking a Shell ROP, one work
item per frame, each running vdb_aniso_mesh on that frame. Run in Houdini's Python shell:

    import tops_mesh_network; tops_mesh_network.build()

NOT RUN here (no Houdini). Parameter names are the internal names as we know them from the
Houdini 20 docs; if a set() fails, check the name with node.parms() (labels are in the recipe).
"""
import hou

# Houdini expands $HIP and $F4 per frame (the work item's frame): one explicit file per task.
COMMAND = ("vdb_aniso_mesh $HIP/cache/fluid.$F4.h5part -q --threads 0 "
           "--vdb $HIP/mesh/fluid.$F4.vdb --obj $HIP/mesh/fluid.$F4.obj")


def build(start=1, end=240, command=COMMAND, name="aniso_mesh"):
    ropnet = hou.node("/out")
    shell = ropnet.node(name) or ropnet.createNode("shell", name)
    shell.parm("command").set(command)          # label "Command"
    shell.parm("trange").set(1)                 # "Valid Frame Range": Render Frame Range
    shell.parmTuple("f").deleteAllKeyframes()
    shell.parmTuple("f").set((start, end, 1))   # Start/End/Inc

    topnet = hou.node("/obj").node("mesh_tops") or hou.node("/obj").createNode("topnet", "mesh_tops")
    fetch = topnet.node("mesh_frames") or topnet.createNode("ropfetch", "mesh_frames")
    fetch.parm("roppath").set(shell.path())     # label "ROP Path"
    fetch.parm("framesperbatch").set(1)         # label "Frames per Batch": one frame per work item
    fetch.setDisplayFlag(True)
    fetch.moveToGoodPosition()
    return fetch
