"""Space Shuttle Remote Manipulator System: open finite-element model of the arm and its
modal data files (report ch. 3; docs/srms_model.md).

``arm`` reads the arm data (``arm.toml``), ``beam`` holds the 3-D beam element,
``fe_model`` assembles the arm and solves for its modes, ``modal_data`` writes, reads and
validates modal data files, ``generate`` writes one file per configuration (``modes/``).
"""
