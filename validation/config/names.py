"""The names a suite may use for things decorval builds itself: procedural decors and views.

They are the allowed values of ``[[decors]] procedural`` and ``[images] decors`` / ``views``;
:mod:`validation.cases.decor` and :mod:`validation.cases.views` build exactly these (a test holds
them to it).
"""

#: Procedural decors (:func:`validation.cases.decor.procedural`).
PROCEDURAL_DECORS = ("wood_knot", "tile_grout", "rusted_metal", "lacquer_fine")
#: Named views of the table (:func:`validation.cases.views.named_views`).
VIEW_NAMES = ("top_light_down", "fig6_cam70_light45", "grazing_80", "grazing_85")
