ivory_module(data ivory_model nlohmann_json::nlohmann_json assimp::assimp PkgConfig::OIIO)
