"""Count the particles ParaView's OpenFOAM reader sees in a case's cloud:

    pvpython count_cloud.py CASE.foam "Decomposed Case"|"Reconstructed Case" TIME [CLOUD]

prints the number of points of lagrangian/CLOUD (default demCloud) at TIME.
Used by tests/solver/test_parallel.sh.
"""
import sys

from paraview.simple import MergeBlocks, OpenFOAMReader

case, kind, time = sys.argv[1], sys.argv[2], float(sys.argv[3])
cloud = sys.argv[4] if len(sys.argv) > 4 else "demCloud"
r = OpenFOAMReader(FileName=case)
r.CaseType = kind
r.MeshRegions = [f"lagrangian/{cloud}"]
r.UpdatePipelineInformation()
m = MergeBlocks(Input=r)
m.UpdatePipeline(time)
print(m.GetDataInformation().GetNumberOfPoints())
