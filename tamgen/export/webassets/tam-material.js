const SHADERS = /*TAMGEN:SHADERS*/null;
