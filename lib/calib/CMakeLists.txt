# Targets of this module are defined here (see the module's headers for what it offers).
