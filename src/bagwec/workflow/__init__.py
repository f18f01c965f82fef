"""Layer 9, workflow: one assembly of a case (`bagwec.workflow.case.assemble`) and the jobs
built on it: ``simulate``, ``export-fmu``, ``run`` (report) and ``batch``.
"""
