"""The lab in the browser: the simulated rig live, its controllers and the operator's hands.

``pendolo lab`` serves a page (plain HTML, CSS and JavaScript in ``static/``) that draws
the rig to scale with strip charts of phi, x and the duty, and has the rig's buttons START
and RESET, a finger's TAP on the cart, a choice of controller and the cascade's six gains on
sliders. The parts:

- :mod:`pendolo.lab.session`: the rig, its controller and the operator (no networking);
- :mod:`pendolo.lab.clock`: the simulated time against the wall clock;
- :mod:`pendolo.lab.protocol`: the page's messages;
- :mod:`pendolo.lab.server`: the aiohttp server, the WebSocket, the tabs.

docs/lab.md tells how to use it and documents the messages. aiohttp is the extra
``pendolo[lab]``; only :mod:`pendolo.lab.server` needs it.
"""
