"""What a user can add: the registries of profiles, time schedules, stopping rules and
schemes, the loading of plugin files and packages, and the provenance that names them.

Plugin authors import from ``tipcli.plugins``, the face of this layer."""
