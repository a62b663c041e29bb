"""Co-simulation: FMU slaves over fmpy, Python blocks, the graph, master algorithms, recorder.

    system = System("valve_step")
    system.add(FmuSlave("valve", "valve.fmu"))
    system.add(Step("cmd", time=0.1, initial=0.0, final=1.0))
    system.connect("cmd.y", "valve.command")
    result = Master(system, step_size=1e-3, algorithm="gauss-seidel").run(stop_time=1.0)
    result.frame  # pandas DataFrame, units in result.frame.attrs["units"]
"""

from .blocks import Constant, FunctionBlock, Pid, Ramp, StateFeedback, Step, Sum, Table
from .failures import CosimError, GraphError
from .graph import System
from .master import Master, RunResult
from .recorder import read_results, summary, write_results
from .slaves import FmuSlave

__all__ = ["Constant", "CosimError", "FmuSlave", "FunctionBlock", "GraphError", "Master", "Pid", "Ramp", "RunResult",
           "StateFeedback", "Step", "Sum", "System", "Table", "read_results", "summary", "write_results"]
